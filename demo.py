"""``make demo`` / ``./eigenmotion demo``: the core pipeline end to end.

The first part of ``make demo`` (the Makefile then builds the default database
from the bundled avatar): the patent's method, with no Blender at all, on
procedurally drawn stick figures (:mod:`.core.generated.synthetic`):

1. a ring of 12 azimuths × 2 elevations films six motions (one more motion,
   ``raise_arms``, is kept out of the database to show "unknown");
2. every clip becomes one motion template, the templates an eigenspace, the
   eigen-coordinates a B-tree in an SQLite file, saved atomically;
3. the file is opened again read-only; the acceptance threshold is calibrated
   on one set of held-out clips (new azimuths, another elevation, other
   size and position, ragged outlines) and tested on a fresh set.
"""

import pathlib
import time
from dataclasses import dataclass

import numpy as np

from .core import Entry, Matcher, MotionDatabase, MotionTemplate, build_database, calibrate_threshold
from .core.generated.synthetic import MOTIONS, render_clip
from .core.method.summary import format_summary, summarise_database

__all__ = ["DemoResult", "run_demo"]

UNKNOWN_MOTION = "raise_arms"
FRAMES = 24


@dataclass(frozen=True)
class DemoResult:
    """What the demo did. ``rows``: (motion, clips, answered as itself, "unknown", other)."""

    database_path: pathlib.Path
    build_seconds: float
    threshold: float
    rows: tuple
    summary: dict


def _held_out(rng, motions, per_motion):
    for motion in motions:
        for _ in range(per_motion):
            yield motion, render_clip(motion, FRAMES, float(rng.uniform(0, 360)), 15.0,
                                      scale=float(rng.uniform(0.6, 1.0)),
                                      offset=(float(rng.uniform(-60, 60)), 0.0), rng=rng)


def run_demo(out_dir="build/demo", seed=0, per_motion=10):
    """Build a synthetic database, save, reload, calibrate and evaluate it."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    known = [m for m in MOTIONS if m != UNKNOWN_MOTION]
    template = MotionTemplate()
    t0 = time.perf_counter()
    templates, entries = [], []
    for motion in known:
        for az in range(0, 360, 30):
            for el in (0.0, 30.0):
                templates.append(template.transform(render_clip(motion, FRAMES, az, el)))
                entries.append(Entry(motion, f"synthetic_{motion}", 0, FRAMES - 1, 24.0,
                                     float(az), el))
    db = build_database(np.stack(templates), entries, template=template)
    path = db.save(out_dir / "synthetic_motions.sqlite")
    build_seconds = time.perf_counter() - t0

    rng = np.random.default_rng(seed)
    with MotionDatabase.load(path) as loaded:
        calibration = [Matcher(loaded).match_silhouettes(clip).distance
                       for _, clip in _held_out(rng, known, per_motion)]
        threshold = calibrate_threshold(calibration, quantile=0.95)
        matcher = Matcher(loaded, threshold=threshold)
        counts = {m: [0, 0, 0, 0] for m in MOTIONS}
        for motion, clip in _held_out(rng, MOTIONS, per_motion):
            answer = matcher.match_silhouettes(clip).motion
            c = counts[motion]
            c[0] += 1
            c[1 if answer == motion else 2 if answer == "unknown" else 3] += 1
        still = np.repeat(render_clip("walk", 2)[:1], FRAMES, axis=0)
        still_answer = matcher.match_silhouettes(still).motion
    rows = tuple((m, *counts[m]) for m in MOTIONS) + (("(standing still)", 1,
                                                        int(still_answer == "still"), 0, 0),)
    return DemoResult(path, build_seconds, threshold, rows, summarise_database(path))


def print_demo(result):
    """Print the demo's report."""
    print(format_summary(result.summary))
    print(f"\nBuilt and saved in {result.build_seconds:.2f} s; threshold calibrated on "
          f"held-out clips: {result.threshold:.3f}\n")
    print(f"{'motion':<18} {'clips':>5} {'correct':>8} {'unknown':>8} {'other':>6}")
    print("-" * 49)
    for motion, n, right, unknown, other in result.rows:
        note = "  <- not in the database: 'unknown' is right" if motion == UNKNOWN_MOTION else ""
        if motion.startswith("("):
            note = "  <- answered 'still'" if right else "  <- NOT answered 'still'"
        print(f"{motion:<18} {n:>5} {right:>8} {unknown:>8} {other:>6}{note}")
