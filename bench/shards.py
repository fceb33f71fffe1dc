"""A sharded build on one machine: the default library built whole, then as N shards run at
once in processes of their own and merged, then the same on Ray's local cluster (issue 18).

Each run is ``./eigenmotion build`` in a fresh process (Blender's start-up included, as a
worker pays it); the merged database is checked to be the one-machine build's (entries,
coordinates, thresholds). Wall times of one run each, on this machine.

Usage: python -m bench.shards [--shards 2]
"""

import argparse
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np

from tools.package_alias import ROOT, load_package

LAUNCHER = ROOT / "eigenmotion"


def _run(*args):
    return subprocess.Popen([str(LAUNCHER), *map(str, args)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _wait(procs):
    for p in procs:
        _, err = p.communicate()
        if p.returncode:
            raise SystemExit(f"a build failed: {err.strip().splitlines()[-1]}")


# A build on other processes matches the one-process build to float32 rounding, not bit
# for bit: the eigenspace's BLAS sums round differently with another thread count (on an
# AVX-512 machine a merge under OMP_NUM_THREADS=1 moved coordinates by 1.2e-7, a Ray
# build by 3.4e-8, its thresholds by 1e-9 of themselves; the segments were the same).
COORD_TOLERANCE = 1e-5
THRESHOLD_RTOL = 1e-6


def _same(one, path):
    """(whether the database at ``path`` is ``one``'s build: the same entries, coordinates
    within :data:`COORD_TOLERANCE`, thresholds within :data:`THRESHOLD_RTOL` of theirs;
    the largest coordinate difference)."""
    from eigenmotion.core import MotionDatabase

    with MotionDatabase.load(path) as other:
        diff = float(np.abs(one.coordinates() - other.coordinates()).max())
        mine, theirs = one.motion_thresholds, other.motion_thresholds
        thresholds = mine.keys() == theirs.keys() and all(
            abs(mine[m] - theirs[m]) <= THRESHOLD_RTOL * abs(mine[m]) for m in mine)
        return one.entries == other.entries and thresholds and diff <= COORD_TOLERANCE, diff


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shards", type=int, default=2)
    args = parser.parse_args(argv)
    load_package()
    from eigenmotion.core import MotionDatabase

    work = pathlib.Path(tempfile.mkdtemp(prefix="eigenmotion-shards-"))
    n = args.shards
    t0 = time.perf_counter()
    _wait([_run("build", "--out", work / "one.sqlite", "--quiet")])
    one = time.perf_counter() - t0
    t0 = time.perf_counter()
    _wait([_run("build", "--out", work / f"s{i}.sqlite", "--shard", f"{i}/{n}", "--quiet")
           for i in range(n)])
    filmed = time.perf_counter() - t0
    t0 = time.perf_counter()
    _wait([_run("merge", *(work / f"s{i}.sqlite" for i in range(n)), "--out",
                work / "merged.sqlite")])
    merged = time.perf_counter() - t0
    t0 = time.perf_counter()
    _wait([_run("build", "--out", work / "ray.sqlite", "--ray", "--shards", n, "--quiet")])
    on_ray = time.perf_counter() - t0
    with MotionDatabase.load(work / "one.sqlite") as a:
        checks = [_same(a, work / name) for name in ("merged.sqlite", "ray.sqlite")]
        entries = len(a)
    for path in work.iterdir():
        path.unlink()
    work.rmdir()
    print(f"Default library build ({entries} entries) on {os.cpu_count()} cores, one run each")
    print(f"{'how':<34} {'seconds':>8} {'speed-up':>9}")
    print(f"{'one process':<34} {one:8.1f} {1.0:9.2f}")
    print(f"{f'{n} shards at once, then merge':<34} {filmed + merged:8.1f} "
          f"{one / (filmed + merged):9.2f}")
    print(f"{'  (of which the merge)':<34} {merged:8.1f}")
    print(f"{f'Ray, local cluster, {n} shards':<34} {on_ray:8.1f} {one / on_ray:9.2f}")
    print(f"merged and Ray databases = one-process build (entries; coordinates within "
          f"{COORD_TOLERANCE:g}, largest difference {checks[0][1]:.1e} merged and "
          f"{checks[1][1]:.1e} Ray; thresholds within {THRESHOLD_RTOL:g} of themselves): "
          f"{'yes' if all(ok for ok, _ in checks) else 'NO'}")


if __name__ == "__main__":
    main()
