"""Whole-command speed of issue 17: what a user waits for, as whole processes.

Run: /usr/bin/python3 benchmarks/bench_commands.py [--repeat N] [--keep DIR]

Every row runs ``python3 -m ThreePlanesWorkbench ...`` as its own process and
counts the CPU seconds (user + system) of that process and its children
(``resource.getrusage(RUSAGE_CHILDREN)`` around it), the median of ``--repeat``
runs (default 3). CPU seconds, not wall seconds: on a shared machine the wall
clock measures the other users' load (printed first) more than the command.
Each row is printed beside the baseline it is compared with, their ratio and
the issue's goal:

- ``calibrate`` of 1000 poses (12,012 points) against ``calibrate`` of 20;
- ``frames`` of 5000 poses (60,012 points) against a plain baseline that
  imports numpy and scipy and parses the same CSV with the csv module;
- ``robot session run --dry-run`` of 200 poses against ``calibrate`` of 20;
- ``simulate --poses 5000`` (goal: a few seconds, read as at most 5);
- ``calibrate`` of 10,000 poses (120,012 points) against ``calibrate`` of
  1000 (goal: seconds, read as at most 10, and linear in the poses: at most
  10 times the 1000).

Each goal is followed by MET or NOT MET.

The campaigns are the twin's (``simulate --seed 1``), written into a temporary
folder (``--keep DIR`` to keep them). The environment is the user's: BLAS
threads are not pinned.
"""

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PYTHON = sys.executable

#: The plain reader the frames row is compared with: the interpreter, numpy and
#: scipy loaded, and the points CSV parsed into an array, nothing checked.
PLAIN_READER = """
import csv, sys
import numpy, scipy.linalg, scipy.spatial
with open(sys.argv[1], newline="") as f:
    rows = csv.reader(f)
    header = next(rows)
    table = numpy.array([[float(v) for v in row[2:5]] for row in rows])
print(table.shape, file=sys.stderr)
"""


def cpu_seconds(argv, cwd):
    """CPU seconds (user + system) of one process run to its end; refuses a failure."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    run = subprocess.run(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if run.returncode != 0:
        sys.exit(f"{' '.join(map(str, argv))} failed ({run.returncode}): {run.stderr.strip()}")
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def tp(*args):
    return [PYTHON, "-m", "ThreePlanesWorkbench", *map(str, args)]


def median_cpu(argv_of_run, repeat, cwd):
    """Median CPU seconds over ``repeat`` runs; ``argv_of_run(k)`` gives run k's command."""
    return statistics.median(cpu_seconds(argv_of_run(k), cwd) for k in range(repeat))


def calibrate(folder, out):
    return tp("calibrate", "--points", folder / "points.csv", "--motors", folder / "motors.csv",
              "--nominal", folder / "nominal.json", "--out", out)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per row (median; default 3)")
    parser.add_argument("--keep", help="write the campaigns into this folder and keep them")
    args = parser.parse_args()
    from pathlib import Path
    work = Path(args.keep or tempfile.mkdtemp(prefix="tp-bench-commands-"))
    work.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg()
    print(f"machine: {os.cpu_count()} cores, load average {load[0]:.1f} {load[1]:.1f} "
          f"{load[2]:.1f} (1, 5, 15 min); CPU seconds (user + system), median of {args.repeat}")
    try:
        rows = run_rows(work, args.repeat)
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print()
    print(f"| {'work':<52} | {'CPU s':>7} | {'baseline':<40} | {'CPU s':>6} | "
          f"{'ratio':>6} | goal")
    print(f"| {'-' * 52} | {'-' * 7} | {'-' * 40} | {'-' * 6} | {'-' * 6} | ----")
    for work_text, seconds, base_text, base_seconds, goal in rows:
        ratio = None if base_text is None else seconds / base_seconds
        goal = f"{goal}: {verdict(goal, seconds, ratio)}"
        if base_text is None:
            print(f"| {work_text:<52} | {seconds:7.2f} | {'':<40} | {'':>6} | {'':>6} | {goal}")
        else:
            print(f"| {work_text:<52} | {seconds:7.2f} | {base_text:<40} | {base_seconds:6.2f} | "
                  f"{ratio:5.1f}x | {goal}")


def verdict(goal, seconds, ratio):
    """MET or NOT MET of a goal's limits, written ``<= 2.5x`` (ratio to the baseline)
    and ``<= 5 s`` (CPU seconds) in its text."""
    met = True
    for limit, unit in re.findall(r"<= ([0-9.]+) ?(x|s)\b", goal):
        met &= (ratio if unit == "x" else seconds) <= float(limit)
    return "MET" if met else "NOT MET"


def run_rows(work, repeat):
    def simulate_into(name, poses):
        return lambda k: tp("simulate", "--out", work / f"{name}-{k}", "--poses", poses,
                            "--seed", 1)

    # simulate 5000 is a row of its own; its first folder is the frames row's input
    simulate_5000 = median_cpu(simulate_into("c5000", 5000), repeat, ROOT)
    for name, poses in (("c20", 20), ("c200", 200), ("c1000", 1000), ("c10000", 10000)):
        cpu_seconds(simulate_into(name, poses)(0), ROOT)
    c20, c200, c1000, c5000, c10000 = (work / f"{n}-0" for n in
                                       ("c20", "c200", "c1000", "c5000", "c10000"))

    calibrate_20 = median_cpu(lambda k: calibrate(c20, work / f"r20-{k}.json"), repeat, ROOT)
    calibrate_1000 = median_cpu(lambda k: calibrate(c1000, work / f"r1000-{k}.json"),
                                repeat, ROOT)
    calibrate_10000 = median_cpu(lambda k: calibrate(c10000, work / f"r10000-{k}.json"),
                                 repeat, ROOT)
    frames_5000 = median_cpu(lambda k: tp("frames", "--points", c5000 / "points.csv", "--out",
                                          work / f"frames-{k}.csv"), repeat, ROOT)
    plain_5000 = median_cpu(lambda k: [PYTHON, "-c", PLAIN_READER, c5000 / "points.csv"],
                            repeat, ROOT)
    dry_run_200 = median_cpu(lambda k: tp(
        "robot", "session", "run", "--dry-run", "--port", "tpsim://bench?dialect=grbl",
        "--params", c200 / "nominal.json", "--poses", c200 / "true_poses.csv",
        "--journal", work / f"dry-{k}.jsonl", "--cmm", f"file:{c200 / 'points.csv'}"),
        repeat, ROOT)
    return [
        ("calibrate, 1000 poses (12,012 points)", calibrate_1000,
         "calibrate, 20 poses", calibrate_20, "<= 2.5x"),
        ("frames, 5000 poses (60,012 points)", frames_5000,
         "csv module + numpy + scipy, same file", plain_5000, "<= 3x"),
        ("robot session run --dry-run, 200 poses", dry_run_200,
         "calibrate, 20 poses", calibrate_20, "<= 3x"),
        ("simulate --poses 5000", simulate_5000, None, None, "a few seconds, <= 5 s"),
        ("calibrate, 10,000 poses (120,012 points)", calibrate_10000,
         "calibrate, 1000 poses", calibrate_1000, "<= 10 s, <= 10x (linear)"),
    ]


if __name__ == "__main__":
    main()
