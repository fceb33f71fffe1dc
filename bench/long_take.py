"""Adding a long labelled take: peak memory, time and entries of ``add-footage`` (issue 17).

A whole clip taught as one take makes one entry per capture window: thousands for ten
minutes. This films the generated figure walking (``tools/generated_footage``, 160x120,
25 fps) for 1, 2.5, 5 and 10 minutes, copies the synthetic database, runs ``./eigenmotion
add-footage`` on each in a process of its own and reads that process's peak resident
memory from the system (``os.wait4``). ``--baseline DIR`` runs another checkout's
launcher on the same files in the same run, for a before/after table.

Usage: python -m bench.long_take [--minutes 1,2.5,5,10] [--baseline /path/to/old/checkout]
"""

import argparse
import os
import pathlib
import shutil
import subprocess
import tempfile
import time

from tools.generated_footage import write_footage
from tools.package_alias import ROOT, load_package

GOAL_MB = 500


def _synthetic_db(path):
    load_package()
    from eigenmotion.core import Entry, MotionTemplate, build_database
    from eigenmotion.core.generated.synthetic import MOTIONS, render_clip

    mt = MotionTemplate()
    templates, entries = [], []
    for motion in MOTIONS:
        for az in range(0, 360, 30):
            for el in (0.0, 30.0):
                templates.append(mt.transform(render_clip(motion, 30, az, el, shape=(120, 160))))
                entries.append(Entry(motion, f"EM_{motion}", 1, 30, 25.0, float(az), el))
    build_database(templates, entries, template=mt).save(path)
    return path


def _measure(launcher, video, plate, db):
    """(exit status, peak RSS in MB, seconds, last stdout line) of one add-footage run."""
    t0 = time.perf_counter()
    proc = subprocess.Popen([str(launcher), "add-footage", str(video), "--db", str(db),
                             "--motion", "walk", "--plate", str(plate)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            cwd=launcher.parent)   # `-m tools.launch` resolves from the cwd
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    lines = [ln for ln in out.splitlines() if ln.strip()]
    return proc.returncode, usage.ru_maxrss / 1024, time.perf_counter() - t0, \
        (lines[-1] if lines else "")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", default="1,2.5,5,10")
    parser.add_argument("--baseline", default="", help="another checkout to run the same way")
    args = parser.parse_args(argv)
    runs = [("this checkout", ROOT / "eigenmotion")]
    if args.baseline:
        runs.append(("baseline", pathlib.Path(args.baseline) / "eigenmotion"))
    work = pathlib.Path(tempfile.mkdtemp(prefix="eigenmotion-long-take-"))
    try:
        base_db = _synthetic_db(work / "base.sqlite")
        print(f"add-footage of one take of the generated walk, 160x120 at 25 fps; goal: "
              f"peak memory <= {GOAL_MB} MB\n")
        print(f"{'take':>7} {'code':<14} {'entries':>8} {'peak MB':>8} {'seconds':>8} "
              f"{'db MB':>7}  ok")
        for minutes in (float(m) for m in args.minutes.split(",")):
            frames = int(minutes * 60 * 25)
            video, plate = write_footage(work / f"walk_{minutes:g}min.avi", n=90,
                                         repeat=-(-frames // 90))
            for name, launcher in runs:
                db = work / "db.sqlite"
                shutil.copy(base_db, db)
                code, peak, seconds, said = _measure(launcher, video, plate, db)
                entries = said.split(" entries")[0].rsplit(" ", 1)[-1] if code == 0 else "-"
                print(f"{minutes:>5g} m {name:<14} {entries:>8} {peak:>8.0f} {seconds:>8.1f} "
                      f"{db.stat().st_size / 2**20:>7.0f}  "
                      f"{'yes' if code == 0 and peak <= GOAL_MB else 'no'}"
                      + ("" if code == 0 else f"  (exit {code}: {said})"), flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
