"""semfield.evaluate and semfield.report against the CLI's."""
import subprocess

import pytest

import semfield
from conftest import SMALL, cli


@pytest.fixture(scope="module")
def finished(tiny, tmp_path_factory):
    """A short run with full-size view maps, which S_shadow needs."""
    out = tmp_path_factory.mktemp("run") / "full_maps"
    assert semfield.reconstruct(tiny, out, SMALL, output__view_map_stride=1,
                                report=False)["finished"]
    return out


def test_metrics_are_the_clis(finished, tiny):
    metrics = semfield.evaluate(finished, tiny)
    r = metrics["reconstruction"]
    assert r["chamfer"] > 0 and 0 <= r["fscore"] <= 1  # 40 steps: coarse, but scored
    assert metrics["E_BSE"] is not None and metrics["S_shadow"] is not None
    printed = subprocess.run([cli(), "eval", str(finished), "--truth", str(tiny), "-o",
                              str(finished / "cli_metrics.json")],
                             check=True, capture_output=True, text=True).stdout
    assert printed.strip() == metrics["summary"]


def test_bad_truths_are_input_errors(finished, tiny, tmp_path):
    with pytest.raises(semfield.InputError):
        semfield.evaluate(finished, tmp_path)
    page = semfield.report(finished, views=[1])
    assert page.endswith("report/index.html")
    assert (finished / "report" / "view_001.png").exists()
    with pytest.raises(semfield.InputError, match="fscore_threshold"):
        semfield.evaluate(finished, tiny, fscore_threshold=float("inf"))
    with pytest.raises(semfield.InputError, match="samples: expected an integer"):
        semfield.evaluate(finished, tiny, samples=1000.5)
