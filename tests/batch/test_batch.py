"""`semfield batch` (the Snakemake workflow of batch/): a local batch with a failing specimen,
and a batch on a real single-node Slurm cluster with a requeue in the middle of a training,
whose results must equal the local batch's bit for bit."""
import csv
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest

CLI = os.environ["SEMFIELD_CLI"]
CLUSTER = Path(__file__).with_name("slurm_cluster.sh")
# Tiny reconstructions: 9 views of 96 × 72, a checkpoint every 50 steps; view maps at full
# resolution, which the evaluation needs.
SETTINGS = ("--downsample=1 field.log2_table_size=14 render.target_samples=8192 "
            "occupancy.resolution=32 extract.resolution=64 output.view_map_stride=1 "
            "train.checkpoint_every=50")
SPECIMENS = ("terrace", "pollen", "sic")


def semfield(*args, check=True, **kwargs):
    out = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True, **kwargs)
    if check and out.returncode != 0:
        raise AssertionError("semfield {} exited {}:\n{}{}".format(
            " ".join(map(str, args)), out.returncode, out.stdout, out.stderr))
    return out


@pytest.fixture(scope="module")
def acquisitions(tmp_path_factory):
    """Thermo Fisher TIFFs (3Q) of three built-in specimens, with their truth."""
    root = tmp_path_factory.mktemp("acquisitions")
    for name in SPECIMENS:
        semfield("simulate", "--specimen", name, "--size", 96, 72, "--tilt-min", -20,
                 "--tilt-max", 20, "--tilt-step", 10, "--shadow-rays", 4, "--detector", "3Q",
                 "--single-axis-stage", "--tiff", "fei", "-o", root / name)
    return root


def write_table(path, acquisitions, names, steps):
    with open(path, "w") as f:
        f.write("specimen,files,settings,truth\n")
        for name in names:
            source = name if name in SPECIMENS else "terrace"
            f.write("{},{},{} train.steps={},{}\n".format(
                name, acquisitions / source / "tiff", SETTINGS, steps, acquisitions / source))


def read_summary(folder):
    with open(folder / "summary.csv") as f:
        return {row["specimen"]: row for row in csv.DictReader(f)}


def mesh(folder, name):
    return (folder / name / "run" / "reconstruction" / "mesh.ply").read_bytes()


def test_a_local_batch_summarises_every_specimen_and_a_failed_one_runs_again(
        acquisitions, tmp_path):
    # A fourth specimen whose folder holds a TIFF cut short.
    broken = tmp_path / "broken"
    shutil.copytree(acquisitions / "terrace" / "tiff", broken)
    damaged = sorted(broken.glob("*.tif"))[2]
    damaged.write_bytes(damaged.read_bytes()[:3000])
    table = tmp_path / "table.csv"
    write_table(table, acquisitions, SPECIMENS, 300)
    with open(table, "a") as f:
        f.write("broken,{},{} train.steps=300,\n".format(broken, SETTINGS))
    out = tmp_path / "batch"
    first = semfield("batch", table, "-o", out, "--threads", 1, "--cores", 2, check=False)
    assert first.returncode == 1, first.stdout + first.stderr
    assert "1 of 4 specimens not done" in first.stderr + first.stdout

    summary = read_summary(out)
    assert list(summary) == [*SPECIMENS, "broken"]  # the table's order
    for name in SPECIMENS:
        row = summary[name]
        assert row["status"] == "done", row
        assert int(row["triangles"]) > 1000
        assert float(row["Sq_um"]) > 0 and float(row["chamfer_um"]) > 0
        assert 0 < float(row["memory_estimate_mb"]) < 4096
        assert float(row["seconds"]) > 0
        assert (out / row["picture"]).is_file() and (out / row["report"]).is_file()
    assert summary["broken"]["status"] == "failed"
    assert summary["broken"]["failed_stage"] == "import and coarse geometry"
    assert damaged.name in summary["broken"]["reason"]
    page = (out / "index.html").read_text()
    assert "3 done, 1 failed" in page
    assert page.count("<img") == 3 and damaged.name in page

    # The file mended, the same command runs the failed specimen alone.
    shutil.copy(acquisitions / "terrace" / "tiff" / damaged.name, damaged)
    before = {name: (out / name / "summary.json").stat().st_mtime_ns for name in SPECIMENS}
    again = semfield("batch", table, "-o", out, "--threads", 1, "--cores", 2)
    assert "batch done: 4 specimens" in again.stderr + again.stdout
    assert read_summary(out)["broken"]["status"] == "done"
    assert before == {name: (out / name / "summary.json").stat().st_mtime_ns for name in SPECIMENS}
    assert mesh(out, "broken") == mesh(out, "terrace")  # the same files and settings


def test_a_table_is_checked_before_any_job_runs(acquisitions, tmp_path):
    files = acquisitions / "terrace" / "tiff"
    cases = {
        "specimen,folder\nx,{}\n": "unknown column 'folder'",
        "specimen,files\nx,{}\nx,{}\n": "the specimen 'x' appears twice",
        "specimen,files\nlogs,{}\n": "the batch's own folder name",
        "specimen,files\na b,{}\n": "must be letters, digits",
        "specimen,files,settings\nx,{},train.stepz=3\n": "train.stepz",
        "specimen,files,settings\nx,{},train.steps=-3\n": "train.steps",
        "specimen,files\nx,{}/nowhere\n": "is not a folder",
        "specimen,files\n": "names no specimen",
    }
    for text, message in cases.items():
        table = tmp_path / "table.csv"
        table.write_text(text.replace("{}", str(files)))
        out = semfield("batch", table, "-o", tmp_path / "out", check=False)
        assert out.returncode == 2, (text, out.stdout, out.stderr)
        assert message in out.stderr, (text, out.stderr)
    # Another command's folder (here a copy of a simulation's manifest) is not the batch's.
    other = tmp_path / "other"
    other.mkdir()
    shutil.copy(acquisitions / "terrace" / "outputs.json", other)
    table = tmp_path / "table.csv"
    table.write_text("specimen,files\nx,{}\n".format(files))
    out = semfield("batch", table, "-o", other, check=False)
    assert out.returncode == 2 and "holds the outputs of `semfield simulate`" in out.stderr, out
    assert not (other / "config.json").exists()
    # A folder of folders: one specimen per folder; a dry run runs nothing.
    folders = tmp_path / "folders"
    for name in ("a", "b"):
        shutil.copytree(files, folders / name)
    dry = semfield("batch", folders, "-o", tmp_path / "dry", "--dry-run")
    assert "rule run:" in dry.stdout and "specimen=b" in dry.stdout, dry.stdout
    assert not (tmp_path / "dry" / "a").exists()


@pytest.fixture
def cluster(tmp_path):
    state = tmp_path / "slurm"
    start = subprocess.run(["bash", CLUSTER, "start", state], capture_output=True, text=True)
    if start.returncode == 77:
        pytest.skip(start.stderr.strip())
    assert start.returncode == 0, start.stdout + start.stderr
    os.environ["SLURM_CONF"] = str(state / "slurm.conf")
    yield state
    subprocess.run(["bash", CLUSTER, "stop", state], check=True)
    del os.environ["SLURM_CONF"]


def scontrol_job(job):
    out = subprocess.run(["scontrol", "show", "job", "-o", job], capture_output=True, text=True)
    return dict(field.split("=", 1) for field in out.stdout.split() if "=" in field)


def test_slurm_batch_with_a_requeue_equals_the_local_batch(acquisitions, cluster, tmp_path):
    steps = 700
    table = tmp_path / "table.csv"
    write_table(table, acquisitions, SPECIMENS, steps)
    local = tmp_path / "local"
    semfield("batch", table, "-o", local, "--threads", 1, "--cores", 2)

    out = tmp_path / "slurm_batch"
    command = [CLI, "batch", table, "-o", out, "--threads", 1, "--slurm", "--partition", "test",
               "--time", 30]
    log = open(tmp_path / "batch.log", "w+")  # a pipe could fill and stall Snakemake
    batch = subprocess.Popen(list(map(str, command)), stdout=log, stderr=subprocess.STDOUT)
    try:
        # Requeue the pollen's reconstruction job once its training has passed a checkpoint.
        state = out / "pollen" / "run" / "reconstruction" / "checkpoint" / "state.json"
        requeued, step = None, 0
        deadline = time.monotonic() + 300
        while requeued is None and batch.poll() is None and time.monotonic() < deadline:
            if state.exists():
                try:
                    step = int(state.read_text().split('"step":')[1].split(",")[0])
                except (IndexError, ValueError):
                    step = 0  # being replaced
            if 100 <= step < steps - 200:
                job = subprocess.run(["squeue", "-h", "-n", "semfield-run-pollen", "-t", "R",
                                      "-o", "%i"], capture_output=True, text=True).stdout.strip()
                if job:
                    subprocess.run(["scontrol", "requeue", job], check=True)
                    requeued = job
            time.sleep(0.2)
        batch.wait(timeout=600)
    finally:
        if batch.poll() is None:
            batch.kill()
            batch.wait()
    log.seek(0)
    output = log.read()
    assert requeued is not None, "the pollen's training was never seen running:\n" + output
    assert batch.returncode == 0, output
    assert scontrol_job(requeued).get("Restarts") == "1"
    run_log = (out / "logs" / "pollen" / "run.log").read_text()
    assert run_log.count("stage 3/3 reconstruct") == 2, run_log  # stopped, then continued
    assert run_log.count("=== semfield batch: job started") == 2, run_log
    assert "resumed from" in run_log, run_log
    resumed = int(run_log.split("resumed from")[1].split("at step")[1].split()[0])
    assert 100 <= resumed < steps, run_log
    for name in SPECIMENS:
        assert mesh(out, name) == mesh(local, name), name
        assert read_summary(out)[name]["status"] == "done"
