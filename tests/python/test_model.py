"""semfield.Model: the trained field of a result folder."""
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import semfield


def test_sdf_signs_gradient_and_the_mesh_on_its_zero_set(finished):
    model = semfield.Model.load(finished)
    assert model.step == 40
    vertices, triangles = model.extract_mesh()
    assert vertices.shape[1] == 3 and triangles.dtype == np.int32
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    centre = (lo + hi) / 2
    # Far above the specimen: outside (positive); the substrate's inside below z = 0: negative.
    above = [centre[0], centre[1], hi[2] + 0.3 * (hi[2] - lo[2])]
    below = [centre[0], centre[1], -0.05 * (hi[2] - lo[2])]
    values = model.sdf([above, below])
    assert values.shape == (2,)
    assert values[0] > 0 > values[1]
    # The extracted vertices lie on the zero level set (to a fraction of the 64-grid's cell).
    cell = (hi - lo).max() / 64
    on_surface = model.sdf(vertices[::50])
    assert np.abs(on_surface).max() < cell
    # The gradient is the field's derivative: integrated along a short segment it gives the
    # difference of the values at its ends (the encoding is piecewise trilinear, so central
    # differences would jump wherever a stencil straddles a grid cell's face).
    points = vertices[::100] + 0.3 * cell
    f, g = model.sdf_and_gradient(points)
    np.testing.assert_allclose(f, model.sdf(points), rtol=1e-6, atol=1e-9)
    h = 0.1 * cell
    t = np.linspace(-h, h, 2001)
    for k in range(3):
        step = np.zeros(3)
        step[k] = 1
        along = points[:, None, :] + t[None, :, None] * step
        _, g_along = model.sdf_and_gradient(along.reshape(-1, 3))
        integral = np.trapz(g_along[:, k].reshape(len(points), len(t)), t, axis=1)
        difference = model.sdf(points + h * step) - model.sdf(points - h * step)
        np.testing.assert_allclose(integral, difference, atol=0.01 * np.abs(difference).max())


def test_meshes_at_other_resolutions_and_regions(finished):
    model = semfield.Model.load(finished)
    full_v, full_t = model.extract_mesh()
    coarse_v, coarse_t = model.extract_mesh(resolution=32)
    assert 0 < len(coarse_t) < len(full_t) / 2
    lo, hi = full_v.min(axis=0), full_v.max(axis=0)
    mid = (lo + hi) / 2
    # A quarter of the box, at the same 64 samples along its longest side: finer cells.
    part_v, part_t = model.extract_mesh(region=[lo[0], lo[1], lo[2], mid[0], mid[1], hi[2]])
    assert len(part_t) > 0
    cell = (hi - lo).max() / 64
    # Up to one block of 8 of the region's voxels past its upper faces (the extraction
    # evaluates whole blocks: docs/outputs.md).
    block = 8 * np.max([mid[0] - lo[0], mid[1] - lo[1], hi[2] - lo[2]]) / 63
    assert (part_v[:, 0] <= mid[0] + block).all() and (part_v[:, 1] <= mid[1] + block).all()
    with pytest.raises(semfield.InputError, match="region"):
        model.extract_mesh(region=[1e6, 1e6, 1e6, 2e6, 2e6, 2e6])


def test_rendered_views_and_the_detector_model(finished):
    model = semfield.Model.load(finished)
    maps = model.render_view(2, stride=4)
    assert maps["depth"].shape == (9, 12) and maps["normal"].shape == (9, 12, 3)
    assert maps["bse_predicted"].shape == (4, 9, 12) and maps["mask"].shape == (4, 9, 12)
    written = np.load(finished / "views" / "002.npz")
    both = np.isfinite(written["depth_map"]) & np.isfinite(maps["depth"])
    assert both.mean() > 0.5
    np.testing.assert_allclose(maps["depth"][both], written["depth_map"][both], rtol=1e-5)
    np.testing.assert_allclose(maps["mask"], written["shadow_mask"])
    learned = json.loads((finished / "bse_parameters.json").read_text())
    detector = model.detector
    for key in ("c", "d", "e", "p", "segment_azimuths_deg"):
        np.testing.assert_allclose(detector[key], learned[key], rtol=1e-9, atol=1e-12)
    with pytest.raises(semfield.InputError, match=r"'view': 9 is not a view of the dataset \(1…5\)"):
        model.render_view(9)
    assert model.dataset is not None and len(model.dataset) == 5
    assert model.dataset.views[1].depth.shape == (36, 48)


def test_loading_what_is_not_a_result_names_the_file(tmp_path):
    with pytest.raises(semfield.InputError, match="dataset.json"):
        semfield.Model.load(tmp_path)


def test_threads_that_share_a_model_get_what_one_thread_gets(finished):
    # The calls release the GIL and run at once, each with buffers of its own (the field keeps
    # no state between calls). Batches of different sizes, so that each call sizes its own.
    model = semfield.Model.load(finished)
    vertices, _ = model.extract_mesh()
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    rng = np.random.default_rng(3)
    batches = [lo + (hi - lo) * rng.random((20000 + 7000 * k, 3)) for k in range(4)]
    alone = [model.sdf_and_gradient(points) for points in batches]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(model.sdf_and_gradient, batches * 4))
    for k, (f, g) in enumerate(together):
        np.testing.assert_array_equal(f, alone[k % 4][0])
        np.testing.assert_array_equal(g, alone[k % 4][1])
    # Views rendered from threads of a freshly loaded model (the first call extracts the
    # surface they are rendered against) are those rendered one after another.
    fresh = semfield.Model.load(finished)
    with ThreadPoolExecutor(3) as pool:
        rendered = list(pool.map(lambda v: fresh.render_view(v, stride=2), [1, 2, 3]))
    for view, maps in zip([1, 2, 3], rendered):
        np.testing.assert_array_equal(maps["normal"], model.render_view(view, stride=2)["normal"])


def test_arguments_are_checked_as_the_cli_checks_them(finished):
    model = semfield.Model.load(finished)
    # reshape(-1, 3) regrouped these into other points without a word.
    for shape in [(3, 4), (2, 4, 3), (4, 2)]:
        with pytest.raises(semfield.InputError, match=r"points: expected \(N, 3\)"):
            model.sdf(np.zeros(shape))
    assert model.sdf(np.zeros(3)).shape == (1,)
    assert model.sdf([]).shape == (0,)
    with pytest.raises(semfield.InputError, match="NaN"):
        model.sdf([[0.0, np.nan, 0.0]])
    with pytest.raises(semfield.InputError, match="points: not an array of numbers"):
        model.sdf_and_gradient([["a", "b", "c"]])
    for resolution in (-5, 4, 5000):
        with pytest.raises(semfield.InputError, match="resolution"):
            model.extract_mesh(resolution)
    with pytest.raises(semfield.InputError, match="resolution: expected an integer"):
        model.extract_mesh(64.5)
    with pytest.raises(semfield.InputError, match="region"):
        model.extract_mesh(region=[0, 0, np.nan, 1, 1, 1])
    with pytest.raises(semfield.InputError, match="region"):
        model.extract_mesh(region=[1, 0, 0, 0, 1, 1])  # xmin > xmax
    with pytest.raises(semfield.InputError, match="view: expected an integer"):
        model.render_view(1.5)
    with pytest.raises(semfield.InputError, match="region"):
        semfield.extract(finished, region=[0, 0, 0, 1, 1])
