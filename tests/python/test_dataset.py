"""semfield.read_dataset and semfield.simulate: the arrays, their memory and the errors."""
import gc

import matplotlib.image
import numpy as np
import pytest

import semfield


def test_views_images_and_cameras(tiny):
    data = semfield.read_dataset(tiny)
    assert len(data) == 5 and len(data.views) == 5  # −15°, 0°, 15°, and ±15° about x
    assert (data.width, data.height, data.segment_count) == (48, 36, 4)
    assert data.manifest["projection"] == "orthographic"
    assert data.manifest["um_per_unit"] > 0
    assert data.manifest["truth"] == "truth"
    view = data.views[1]
    assert view.index == 2 and view.has_bse and view.has_depth
    assert view.depth.dtype == np.float32 and view.depth.shape == (36, 48)
    assert view.confidence.shape == (36, 48)
    assert len(view.segments) == 4 and view.segments[0].dtype == np.uint8
    assert view.se is None  # simulated with se=False
    # The segment images are the PNGs' pixels.
    png = matplotlib.image.imread(str(tiny / "Q3" / "002.png"))
    np.testing.assert_allclose(view.segments[2] / 255.0, png, atol=1e-6)
    # The untilted view looks straight down: its beam is −z.
    np.testing.assert_allclose(view.camera.view_direction, [0, 0, -1], atol=1e-9)
    assert view.camera.K.shape == (3, 3) and view.camera.R.shape == (3, 3)
    assert (view.camera.width, view.camera.height) == (48, 36)


def test_arrays_are_views_into_the_dataset_not_copies(tiny):
    data = semfield.read_dataset(tiny)
    depth = data.views[0].depth
    depth[3, 4] = 123.0
    assert data.views[0].depth[3, 4] == 123.0  # the same memory, read again
    segment = data.views[0].segments[1]
    assert not segment.flags["OWNDATA"]
    # An array keeps its dataset alive.
    del data
    gc.collect()
    assert depth[3, 4] == 123.0
    assert segment.sum() > 0


def test_bad_datasets_are_input_errors_naming_the_file(tmp_path, tiny):
    with pytest.raises(semfield.InputError) as error:
        semfield.read_dataset(tmp_path / "missing")
    assert "missing" in str(error.value)
    assert issubclass(semfield.InputError, ValueError)
    broken = tmp_path / "broken"
    import shutil
    shutil.copytree(tiny, broken)
    (broken / "camera" / "002.npz").write_bytes(b"not a zip")
    with pytest.raises(semfield.InputError, match="002.npz"):
        semfield.read_dataset(broken)
    with pytest.raises(semfield.InputError, match="specimen"):
        semfield.simulate(tmp_path / "x", "teapot", size=(32, 24))


def test_a_microscopes_tiffs_are_imported(tmp_path):
    semfield.simulate(tmp_path / "sim", "pollen", size=(40, 30), tilt_range=(-10, 10),
                      tilt_step=10, shadow_rays=2, se=False, single_axis_stage=True,
                      tiff="zeiss")
    summary = semfield.import_tiffs(tmp_path / "sim" / "tiff", tmp_path / "imported")
    assert summary["views"] == len(semfield.read_dataset(tmp_path / "sim"))
    assert summary["detector"] == "4Q"
    assert {f["vendor"] for f in summary["files"]} == {"zeiss"}
    data = semfield.read_dataset(tmp_path / "imported")
    assert len(data) == summary["views"] and not data.views[0].has_depth  # cameras only: coarse comes next
    assert data.views[0].segments[0].shape == (30, 40)
    with pytest.raises(semfield.InputError):
        semfield.import_tiffs(tmp_path / "nothing", tmp_path / "x")


def test_exports_without_metadata_are_imported_with_their_views_csv(tmp_path):
    semfield.simulate(tmp_path / "sim", "pollen", size=(40, 30), tilt_range=(-10, 10),
                      tilt_step=10, shadow_rays=2, se=False, single_axis_stage=True,
                      export="jpeg")
    assert (tmp_path / "sim" / "export" / "views.csv").exists()
    summary = semfield.import_tiffs(tmp_path / "sim" / "export", tmp_path / "imported")
    assert summary["views"] == len(semfield.read_dataset(tmp_path / "sim"))
    assert {f["vendor"] for f in summary["files"]} == {"none"}
    truth, data = semfield.read_dataset(tmp_path / "sim"), semfield.read_dataset(tmp_path / "imported")
    assert np.allclose(truth.views[0].camera.R, data.views[0].camera.R, atol=1e-9)
    with pytest.raises(semfield.InputError, match="export"):
        semfield.simulate(tmp_path / "other", "pollen", size=(40, 30), export="jpeg")
    # Without the pixel size: refused, or measured in pixels.
    table = tmp_path / "sim" / "export" / "views.csv"
    table.write_text("".join(line.rsplit(",", 1)[0] + "\n"
                             for line in table.read_text().splitlines()))
    with pytest.raises(semfield.InputError, match="no pixel size"):
        semfield.import_tiffs(tmp_path / "sim" / "export", tmp_path / "unscaled")
    summary = semfield.import_tiffs(tmp_path / "sim" / "export", tmp_path / "unscaled",
                                    pixel_units=True)
    assert any("pixels" in a for a in summary["assumptions"])
    assert "scene_unit: px" in (tmp_path / "unscaled" / "scene.yaml").read_text()
    assert semfield.read_dataset(tmp_path / "unscaled").views[0].camera.K[0, 0] == 1


def test_tilts_no_file_records_are_estimated_from_the_images(tmp_path):
    tilts = [-9, -6, -3, 0, 3, 6, 9]
    semfield.simulate(tmp_path / "sim", "pollen", size=(256, 192), bse=False, export="png",
                      views=",".join(f"x:{t}" if t else "none:0" for t in tilts))
    table = tmp_path / "sim" / "export" / "views.csv"
    table.write_text("".join(",".join(line.split(",")[:1] + line.split(",")[2:]) + "\n"
                             for line in table.read_text().splitlines()))
    with pytest.raises(semfield.InputError, match="tilt estimate"):
        semfield.import_tiffs(tmp_path / "sim" / "export", tmp_path / "refused")
    summary = semfield.import_tiffs(tmp_path / "sim" / "export", tmp_path / "imported",
                                    tilt="estimate")
    estimated = [f["tilt_deg"] for f in sorted(summary["files"], key=lambda f: f["view"])]
    assert all(f["tilt_estimated"] for f in summary["files"])
    assert np.allclose(estimated, tilts, atol=0.5), estimated  # the truth's mean is 0
    assert any(a.startswith("tilt estimate") for a in summary["assumptions"])
