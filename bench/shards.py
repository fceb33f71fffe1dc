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


def _same(one, path):
    from eigenmotion.core import MotionDatabase

    with MotionDatabase.load(path) as other:
        return (one.entries == other.entries and one.motion_thresholds == other.motion_thresholds
                and np.array_equal(one.coordinates(), other.coordinates()))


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
        same = all(_same(a, work / name) for name in ("merged.sqlite", "ray.sqlite"))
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
    print(f"merged and Ray databases = one-process build (entries, coordinates, thresholds): "
          f"{'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
