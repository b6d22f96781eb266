#!/usr/bin/env python3
"""Snakemake's --cluster-status for Slurm: prints running, success or failed for a job ID.

scontrol answers from the controller's memory (no accounting database needed, which a
single-node or small cluster may not run); sacct once the controller has forgotten the job.
A requeued or preempted-and-requeued job counts as running: it continues from its checkpoint.
"""
import subprocess
import sys

# A requeue held for an administrator (REQUEUE_HOLD, SPECIAL_EXIT) does not run again by
# itself: failed, so that the batch goes on and its summary names the stage.
RUNNING = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED",
           "REQUEUE_FED", "RESIZING", "RESV_DEL_HOLD", "SIGNALING", "STAGE_OUT", "STOPPED"}


def state(job):
    """The job's state; None if neither the controller nor accounting knows it, "PENDING"
    while the controller does not answer (Snakemake asks again)."""
    try:
        out = subprocess.run(["scontrol", "show", "job", "-o", job], capture_output=True,
                             text=True)
    except OSError:
        return "PENDING"  # scontrol itself not there for a moment: ask again
    if out.returncode == 0:
        for field in out.stdout.split():
            if field.startswith("JobState="):
                return field.split("=", 1)[1]
    elif "invalid job id" not in out.stderr.lower():
        return "PENDING"
    try:
        out = subprocess.run(["sacct", "-j", job, "-X", "-n", "-P", "-o", "State"],
                             capture_output=True, text=True)
    except OSError:
        return None  # no accounting tools
    if out.returncode == 0 and out.stdout.strip():
        return out.stdout.split()[0]  # "CANCELLED by 0" → CANCELLED
    return None


def main():
    job = sys.argv[1].split(";")[0]  # sbatch --parsable prints "ID" or "ID;CLUSTER"
    s = state(job)
    if s is None:
        print("failed")  # unknown to the controller and to accounting
    elif s == "COMPLETED":
        print("success")
    elif s in RUNNING:
        print("running")
    else:
        print("failed")


if __name__ == "__main__":
    main()
