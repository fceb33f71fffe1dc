"""Benchmark that chooses the default template size (``make bench-template``).

A database of the synthetic stick-figure motions filmed from 8 azimuths × 2
elevations is built at each template size; held-out clips from random
azimuths, another elevation, another size and position, with ragged outlines,
are matched against it. Columns: top-1 accuracy, milliseconds per template
(24 frames of 240×320), the eigenspace dimension kept (95 % variance), and
ring views whose motion is too small to register at that size ("still"), for
each template mode and number of phases.

Usage: python -m bench.template [--sizes 16 32 64 128 256] [--trials 12] [--phases 2 1]
"""

import argparse
import time

import numpy as np

from eigenmotion.core import Entry, Matcher, MotionTemplate, StillMotionError, build_database
from eigenmotion.core.generated.synthetic import MOTIONS, render_clip


def run(sizes, trials, seed, weighting="recency", mode="both", phases=2):
    ring = [(m, az, el, render_clip(m, 24, az, el))
            for m in MOTIONS for az in range(0, 360, 45) for el in (0.0, 30.0)]
    rng = np.random.default_rng(seed)
    held_out = [(m, render_clip(m, 24, float(rng.uniform(0, 360)), 15.0, scale=0.8,
                                offset=(20, -10), rng=rng))
                for m in MOTIONS for _ in range(trials)]
    rows = []
    for size in sizes:
        mt = MotionTemplate(size=size, weighting=weighting, mode=mode, phases=phases)
        t0 = time.perf_counter()
        X, entries = [], []
        for m, az, el, clip in ring:
            try:
                X.append(mt.transform(clip))
            except StillMotionError:  # too small a change to survive at this size
                continue
            entries.append(Entry(m, azimuth_deg=az, elevation_deg=el))
        per_template = (time.perf_counter() - t0) / len(ring)
        X = np.stack(X)
        db = build_database(X, entries, template=mt, n_components=0.95)
        matcher = Matcher(db)
        hits = sum(matcher.match_silhouettes(clip).motion == m for m, clip in held_out)
        rows.append((size, hits / len(held_out), per_template * 1e3, db.eigenspace.n_components_,
                     len(ring) - len(entries)))
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 32, 48, 64, 128, 256])
    parser.add_argument("--trials", type=int, default=12, help="held-out clips per motion")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--weighting", choices=("recency", "uniform"), default="recency")
    parser.add_argument("--modes", nargs="+", choices=("difference", "overlay", "both"),
                        default=["both", "difference"], help="template modes to compare")
    parser.add_argument("--phases", type=int, nargs="+", default=[2, 1],
                        help="phases to compare (1 = the patent's single overlay)")
    args = parser.parse_args(argv)
    print(f"{len(MOTIONS)} motions, 16 ring views, {args.trials} held-out clips per motion, "
          f"{args.weighting} weighting")
    print(f"{'mode':>10} {'phases':>6} {'size':>5} {'top-1':>7} {'ms/template':>12} "
          f"{'k (95%)':>8} {'still views':>12}")
    print("-" * 66)
    for mode in args.modes:
        for phases in args.phases:
            for size, acc, ms, k, lost in run(args.sizes, args.trials, args.seed, args.weighting,
                                              mode, phases):
                print(f"{mode:>10} {phases:>6} {size:>5} {acc:7.3f} {ms:12.2f} {k:>8} {lost:>12}")


if __name__ == "__main__":
    main()
