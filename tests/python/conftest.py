"""Fixtures of the Python package's tests: a tiny simulated terrace and a short run of it."""
import os

import pytest

import semfield

# The settings of the CLI's small test runs (tests/apps/cli_test.cpp), so that the Python and
# the CLI runs can be compared file for file.
SMALL = {
    "train.steps": 40,
    "train.bse_start_step": 10,
    "train.shadow_mask_start_step": 20,
    "field.log2_table_size": 12,
    "render.target_samples": 8192,
    "occupancy.resolution": 32,
    "extract.resolution": 64,
    "train.log_every": 5,
    "output.view_map_stride": 4,
}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """A 48 × 36 px terrace seen at −15°, 0° and 15° about y and ±15° about x, with truth."""
    path = tmp_path_factory.mktemp("data") / "terrace"
    semfield.simulate(path, "terrace", size=(48, 36), tilt_range=(-15, 15), tilt_step=15,
                      shadow_rays=4, se=False)
    return path


@pytest.fixture(scope="module")
def finished(tiny, tmp_path_factory):
    """A finished short reconstruction of `tiny` (without the report)."""
    out = tmp_path_factory.mktemp("run") / "finished"
    summary = semfield.reconstruct(tiny, out, SMALL, report=False)
    assert summary["finished"], summary
    return out


def cli():
    """The semfield program of this build (ctest sets SEMFIELD_CLI)."""
    path = os.environ.get("SEMFIELD_CLI")
    if not path:
        pytest.skip("SEMFIELD_CLI is not set (run through ctest)")
    return path
