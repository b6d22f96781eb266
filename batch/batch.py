"""The batch workflow's Python side (batch/Snakefile): the commands each job runs, the memory
it asks for, and the summary over all specimens (summary.csv, index.html), written on
success and on failure alike. Standard library only: Snakemake's Python runs it."""
import csv
import html
import io
import json
import math
import os
import re
import shlex

# The stages of a specimen, in order: the file that says each is done, and its log.
STAGES = [
    ("prepare", "{s}/estimate.json", "logs/{s}/prepare.log"),
    ("run", "{s}/.batch/run.done", "logs/{s}/run.log"),
    ("measure", "{s}/measurement.json", "logs/{s}/measure.log"),
    ("evaluate", "{s}/metrics.json", "logs/{s}/evaluate.log"),
]
STAGE_WORDS = {"prepare": "import and coarse geometry", "run": "reconstruction",
               "measure": "surface measurement", "evaluate": "evaluation against the truth"}

# The line each run job starts its log's part with (the log keeps every attempt's).
ATTEMPT_MARKER = "=== semfield batch: job started"

COLUMNS = ["specimen", "status", "failed_stage", "reason", "seconds", "import_s", "coarse_s",
           "reconstruct_s", "memory_estimate_mb", "triangles", "final_loss", "diverging",
           "Sa_um", "Sq_um", "Sz_um", "chamfer_um", "normal_error_deg", "fscore", "E_BSE",
           "report", "picture"]


def run_command(semfield, specimen, name):
    """`semfield run` of one specimen into NAME/run, as one shell-quoted line."""
    words = [semfield, "run", specimen["files"], "-o", os.path.join(name, "run")]
    words += specimen.get("options", []) + specimen.get("settings", [])
    return " ".join(shlex.quote(w) for w in words)


def estimate_command(semfield, specimen, name):
    """`semfield estimate --memory-only` of the reconstruction the run job will make (its
    settings file too, where the table gives `--config=FILE`)."""
    config = [o for o in specimen.get("options", []) if o.startswith("--config=")]
    words = [semfield, "estimate", os.path.join(name, "run", "dataset"), "--memory-only",
             "--json"] + config + specimen.get("settings", [])
    return " ".join(shlex.quote(w) for w in words)


def memory_request_mb(estimate_path, margin, fallback_mb):
    """The reconstruction job's memory: the estimate times the margin, in MiB (the fallback
    where there is no estimate: an acquisition NFH-SEM does not reconstruct)."""
    try:
        with open(estimate_path) as f:
            estimate = json.load(f)
    except (OSError, ValueError):  # not Snakemake's to fail over: the run job says what is wrong
        return fallback_mb
    if not isinstance(estimate, dict) or not estimate.get("memory_bytes"):
        return fallback_mb
    return max(256, math.ceil(margin * estimate["memory_bytes"] / 2**20))


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def _job_number(name):
    try:
        return int(name.rsplit("-", 1)[1].split(".")[0])
    except (IndexError, ValueError):
        return -1


def _failure_reason(log_path):
    """The error the stage's last attempt ended with: semfield's own message where there is
    one, else Slurm's (a time limit, a cancel: its newest job's output), else the log's last
    line."""
    try:
        with open(log_path, errors="replace") as f:
            lines = [line.strip() for line in f if line.strip()]
    except OSError:
        lines = None
    if lines is not None:
        starts = [i for i, line in enumerate(lines) if line.startswith(ATTEMPT_MARKER)]
        lines = lines[starts[-1] + 1:] if starts else lines
        for line in reversed(lines):
            for prefix in ("semfield: error:", "semfield: internal error:"):
                if line.startswith(prefix):
                    return line[len(prefix):].strip()
    folder = os.path.dirname(log_path)
    stage = os.path.splitext(os.path.basename(log_path))[0]
    outputs = [e for e in os.listdir(folder) if e.startswith("slurm-" + stage + "-")] \
        if os.path.isdir(folder) else []
    for entry in sorted(outputs, key=_job_number, reverse=True)[:1]:
        with open(os.path.join(folder, entry), errors="replace") as f:
            for line in reversed(f.readlines()):
                m = re.search(r"slurmstepd\S*: error: (.*)", line)  # "*** JOB 7 ... TIME LIMIT ***"
                if m and "REQUEUE" not in line:
                    return m.group(1).strip(" *")
    if lines is None:
        return ("no log: the job did not start (see Snakemake's log in "
                ".snakemake/log/ and, on Slurm, sbatch's answer there)")
    # CLI11's own last line after a mistyped option says only where to get help.
    lines = [line for line in lines if not line.startswith("Run with --help")]
    return lines[-1] if lines else "the log {} is empty".format(log_path)


def _parameter(measurement, name):
    try:
        return measurement["parameters"][name]["value"]
    except (KeyError, TypeError):
        return None


def _figures(name):
    """The key figures of a finished specimen, from the files its stages wrote."""
    stages = (_read_json(os.path.join(name, "run", "stages.json")) or {}).get("stages", {})
    result = os.path.join(name, "run", "reconstruction")
    record = _read_json(os.path.join(result, "run.json")) or {}
    estimate = _read_json(os.path.join(name, "estimate.json")) or {}
    measurement = _read_json(os.path.join(name, "measurement.json"))
    metrics = _read_json(os.path.join(name, "metrics.json")) or {}
    seconds = {stage: done.get("seconds") for stage, done in stages.items()}
    final_loss = None
    try:  # the last step's loss (run.json's is of its last call, which may have resumed at the end)
        with open(os.path.join(result, "loss_history.csv")) as f:
            rows = list(csv.DictReader(f))
        final_loss = float(rows[-1]["loss"]) if rows else None
    except (OSError, KeyError, ValueError):
        pass
    picture = next((os.path.join(result, "report", p) for p in ("renderings.png", "heightmap.png")
                    if os.path.exists(os.path.join(result, "report", p))), None)
    memory = estimate.get("memory_bytes")
    return {
        "seconds": sum(s for s in seconds.values() if s is not None) or None,
        "import_s": seconds.get("import"),
        "coarse_s": seconds.get("coarse"),
        "reconstruct_s": seconds.get("reconstruct"),
        "memory_estimate_mb": math.ceil(memory / 2**20) if memory else None,
        "triangles": (record.get("mesh") or {}).get("triangles"),
        "final_loss": final_loss,
        # The trainer's own finding: the depth loss ran away once the BSE term settled in.
        "diverging": (record.get("depth_loss") or {}).get("diverging"),
        "Sa_um": _parameter(measurement, "Sa"),
        "Sq_um": _parameter(measurement, "Sq"),
        "Sz_um": _parameter(measurement, "Sz"),
        "chamfer_um": (metrics.get("reconstruction") or {}).get("chamfer"),
        "normal_error_deg": (metrics.get("reconstruction") or {}).get("normal_error_mean_deg"),
        "fscore": (metrics.get("reconstruction") or {}).get("fscore"),
        "E_BSE": metrics.get("E_BSE"),
        "report": os.path.join(result, "report", "index.html")
        if os.path.exists(os.path.join(result, "report", "index.html")) else None,
        "picture": picture,
    }


def _record(name, specimen, status, failed_stage=None, reason=None):
    record = {"specimen": name, "status": status, "failed_stage": failed_stage, "reason": reason,
              "files": specimen["files"]}
    record.update(_figures(name))
    return record


def write_specimen_record(name, specimen, path):
    _write_atomically(path, json.dumps(_record(name, specimen, "done"), indent=2) + "\n")


def _specimen_status(name, specimen):
    """The specimen's record: its summary.json once every stage is done, else the first stage
    not done, failed (its log says why) or not yet run."""
    record = _read_json(os.path.join(name, "summary.json"))
    if record is not None:
        return record
    for stage, done, log in STAGES:
        if stage == "evaluate" and not specimen.get("truth"):
            continue
        if os.path.exists(done.format(s=name)):
            continue
        folder = os.path.dirname(log.format(s=name))
        slurm_outputs = os.path.isdir(folder) and any(
            e.startswith("slurm-" + stage + "-") for e in os.listdir(folder))
        if os.path.exists(log.format(s=name)) or slurm_outputs:
            return _record(name, specimen, "failed", STAGE_WORDS[stage],
                           _failure_reason(log.format(s=name)))
        break
    return _record(name, specimen, "not run")


def _cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return "{:.4g}".format(value)
    return str(value)


def _write_atomically(path, text):
    partial = path + ".partial"
    with open(partial, "w") as f:
        f.write(text)
    os.replace(partial, path)


def write_summary(specimens, csv_path, html_path):
    """summary.csv (one row per specimen, COLUMNS) and index.html (the same with each
    specimen's picture and a link to its report)."""
    records = [_specimen_status(name, specimens[name]) for name in specimens]
    table = io.StringIO(newline="")
    writer = csv.writer(table)
    writer.writerow(COLUMNS)
    for r in records:
        writer.writerow([_cell(r.get(c)) for c in COLUMNS])
    _write_atomically(csv_path, table.getvalue())

    done = sum(r["status"] == "done" for r in records)
    failed = sum(r["status"] == "failed" for r in records)
    shown = [c for c in COLUMNS if c not in ("specimen", "status", "failed_stage", "reason",
                                             "report", "picture")]
    rows = []
    for r in records:
        picture = ('<a href="{0}"><img src="{1}" alt="{2}"></a>'.format(
            html.escape(r["report"] or r["picture"]), html.escape(r["picture"]),
            html.escape(r["specimen"])) if r.get("picture") else "")
        status = html.escape(r["status"])
        if r["status"] == "failed":
            status = '<span class="failed">failed in the {}</span><br>{}'.format(
                html.escape(r["failed_stage"]), html.escape(r["reason"] or ""))
        name = html.escape(r["specimen"])
        if r.get("report"):
            name = '<a href="{}">{}</a>'.format(html.escape(r["report"]), name)
        rows.append("<tr><td>{}</td><td>{}</td><td>{}</td>{}</tr>".format(
            name, picture, status,
            "".join("<td>{}</td>".format(html.escape(_cell(r.get(c)))) for c in shown)))
    page = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>semfield batch</title>
<style>
body {{ font-family: sans-serif; margin: 2em; }}
table {{ border-collapse: collapse; }}
td, th {{ border: 1px solid #ccc; padding: 4px 8px; vertical-align: top; text-align: right; }}
td:nth-child(-n+3), th:nth-child(-n+3) {{ text-align: left; }}
img {{ width: 240px; }}
.failed {{ color: #b00; font-weight: bold; }}
</style></head><body>
<h1>semfield batch</h1>
<p>{total} specimens: {done} done, {failed} failed, {other} not run.
Each specimen's report is linked from its name and picture; summary.csv has the same table.
Seconds are those of each stage's last run (import, coarse geometry, reconstruction);
lengths in µm; Chamfer, normal error, F-score and E_BSE where a truth was given.</p>
<table>
<tr><th>specimen</th><th>picture</th><th>status</th>{header}</tr>
{rows}
</table></body></html>
""".format(total=len(records), done=done, failed=failed, other=len(records) - done - failed,
           header="".join("<th>{}</th>".format(html.escape(c)) for c in shown),
           rows="\n".join(rows))
    _write_atomically(html_path, page)
    return records
