"""semfield.reconstruct: settings, progress, stopping and resuming, the GIL."""
import _thread
import subprocess
import threading
import time

import pytest

import semfield
from conftest import SMALL, cli


def test_progress_reaches_the_callback_and_the_report_is_written(tiny, tmp_path):
    seen = []
    summary = semfield.reconstruct(tiny, tmp_path / "out", SMALL, callback=seen.append)
    assert summary["finished"] and summary["steps"] == 40
    assert [p["step"] for p in seen] == list(range(5, 41, 5))
    assert set(seen[-1]["losses"]) >= {"loss", "depth", "eikonal", "bse"}
    assert seen[-1]["total_steps"] == 40 and seen[-1]["eta_seconds"] >= 0
    assert (tmp_path / "out" / "mesh.ply").exists()
    assert summary["report"] == tmp_path / "out" / "report" / "index.html"  # a pathlib.Path
    assert (tmp_path / "out" / "report" / "renderings.png").exists()


def test_settings_by_keyword_and_bad_settings_name_the_key(tiny, tmp_path):
    summary = semfield.reconstruct(tiny, tmp_path / "kw", SMALL, train__steps=12, report=False)
    assert summary["steps"] == 12
    config = (tmp_path / "kw" / "config.yaml").read_text()
    assert "steps: 12" in config
    with pytest.raises(semfield.InputError, match="train.stepz"):
        semfield.reconstruct(tiny, tmp_path / "bad", {"train.stepz": 5})
    with pytest.raises(semfield.InputError, match="train.steps"):
        semfield.reconstruct(tiny, tmp_path / "bad", {"train.steps": -1})


def test_stopped_by_the_callback_then_resumed_equals_the_cli_run(tiny, tmp_path):
    arguments = " ".join(f"{k}={v}" for k, v in SMALL.items()).split()
    subprocess.run([cli(), "reconstruct", str(tiny), "-o", str(tmp_path / "cli")] + arguments,
                   check=True, capture_output=True)
    out = tmp_path / "py"
    stopped = semfield.reconstruct(tiny, out, SMALL, callback=lambda p: p["step"] >= 10,
                                   report=False)
    assert not stopped["finished"] and stopped["stopped_in"] == "training"
    assert stopped["steps"] == 10
    resumed = semfield.reconstruct(tiny, out, SMALL, resume=True, report=False)
    assert resumed["finished"] and resumed["start_step"] == 10
    assert (out / "mesh.ply").read_bytes() == (tmp_path / "cli" / "mesh.ply").read_bytes()


def test_keyboard_interrupt_stops_with_a_checkpoint(tiny, tmp_path):
    out = tmp_path / "interrupted"
    timer = threading.Timer(3.0, _thread.interrupt_main)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            semfield.reconstruct(tiny, out, SMALL, train__steps=1000000,
                                 train__checkpoint_every=0)
    finally:
        timer.cancel()
    assert (out / "checkpoint").is_dir()
    with pytest.raises(semfield.InputError, match="continue it with resume"):
        semfield.reconstruct(tiny, out, SMALL)  # a fresh run refuses the checkpoint


def test_the_gil_is_released_while_it_runs(tiny, tmp_path):
    result = {}
    worker = threading.Thread(target=lambda: result.update(
        semfield.reconstruct(tiny, tmp_path / "threaded", SMALL, report=False)))
    start = time.monotonic()
    worker.start()
    iterations = 0
    while worker.is_alive():
        iterations += 1  # pure Python: runs only while the reconstruction lets go of the GIL
    seconds = time.monotonic() - start
    worker.join()
    assert result["finished"]
    assert seconds > 0.5
    assert iterations > 100000 * seconds, (iterations, seconds)
