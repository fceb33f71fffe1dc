"""Footage entries on real footage (``make bench-footage``): is the gain real?

Every labelled fall of ``../shared/data/le2i`` is cut into capture windows
(:mod:`eigenmotion.core.footage.entries`) once. Then three databases are
compared on every video, always with the default (avatar) database inside:

* ``none``      — no footage entries (the ``bench-capture`` baseline);
* ``room-out``  — entries from the *other* room's videos (leave one room out:
  a room and people the entries have never seen);
* ``video-out`` — entries from every other video of both rooms (leave one
  video out); the tested video's own entries are never in its database.

Each with ``fall`` entries only (the labelled fall windows), and with
``fall+daily``: also Le2i's daily-life activity as a motion ``daily`` (whole
no-fall clips, and fall clips up to a second before the fall; every 4th
window), so that real footage of everything else has real footage to be near
too.

The Le2i camera looks down about 30°; its azimuth to the person is unknown,
so entries record (0°, 30°). Fall events are scored as in ``bench-capture``.

Finding (make bench-footage, tables in docs/benchmarks.md): entries from the same
room's other videos, daily life included, remove every false alarm (video-out
fall+daily: precision 1.000) but miss 3 more falls (F1 0.933 → 0.928);
entries from the other room do not help (0.754 with daily life, 0.857
without), and fall entries alone add false alarms (video-out 0.846).

Usage: python -m bench.footage_entries [--db build/demo/library.sqlite]
"""

import argparse
import csv
import time

import cv2
import numpy as np

from bench.capture import LE2I, evaluate, print_totals
from eigenmotion.core import InputError, MotionDatabase
from eigenmotion.core.footage.entries import footage_templates, window_entries
from tools.package_alias import ROOT

DAILY_EVERY = 4


def _entries(video, db, motion, a, b, take):
    X, spans, fps = footage_templates(str(video), db, a, b)
    return X, window_entries(motion, spans, fps, (0.0, 30.0), video, take)


def labelled_entries(rows, db):
    """{(room, video): {"fall": (X, entries), "daily": (X, entries)}} (0-based frames).

    ``fall``: the labelled fall window. ``daily``: Le2i's daily-life activity —
    a whole no-fall clip, or a fall clip's frames up to a second before its fall.
    """
    out = {}
    for take, row in enumerate(rows):
        video = LE2I / row["room"] / "Videos" / row["video"]
        n = int(row["decoded_frames"])
        fps = float(row["fps"])
        parts = out.setdefault((row["room"], row["video"]), {})
        if row["label"] == "fall":
            a, b = int(row["fall_start_frame"]) - 1, min(int(row["fall_end_frame"]) - 1, n - 1)
            parts["fall"] = _entries(video, db, "fall", a, b, take)
            daily_end = a - int(fps)
        else:
            daily_end = n - 1
        if daily_end >= int(3 * fps):
            try:
                X, entries = _entries(video, db, "daily", 0, daily_end, take)
            except InputError:  # nobody moves before the fall
                continue
            # Every 4th window (about one a second): long daily clips would otherwise
            # outnumber the falls ten to one and make every refit slow.
            parts["daily"] = (X[::DAILY_EVERY], entries[::DAILY_EVERY])
    return out


def with_footage(db, taught, keep, motions):
    parts = [p for k, v in taught.items() if keep(k) for m, p in v.items() if m in motions]
    X = np.concatenate([p[0] for p in parts])
    return db.with_entries(X, [e for p in parts for e in p[1]]), len(X)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"))
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)
    if not LE2I.is_dir():
        raise SystemExit(f"Le2i data not found at {LE2I}")
    with open(LE2I / "labels.csv") as fh:
        rows = list(csv.DictReader(fh))
    rooms = sorted({r["room"] for r in rows})
    db = MotionDatabase.load(args.db)
    t0 = time.perf_counter()
    taught = labelled_entries(rows, db)
    counts = {m: sum(len(v[m][1]) for v in taught.values() if m in v) for m in ("fall", "daily")}
    print(f"footage entries: {counts['fall']} fall, {counts['daily']} daily-life, cut from "
          f"{len(taught)} videos in {time.perf_counter() - t0:.1f} s; default database "
          f"{len(db)} avatar entries")
    results = {"none": evaluate(rows, db)}
    for motions in (("fall",), ("fall", "daily")):
        tag = "+".join(motions)
        results[f"room-out {tag}"], sizes = [], []
        for room in rooms:
            room_db, n = with_footage(db, taught, lambda k, room=room: k[0] != room, motions)
            sizes.append(f"{room} +{n}")
            results[f"room-out {tag}"] += evaluate([r for r in rows if r["room"] == room], room_db)
        results[f"video-out {tag}"] = []
        for row in rows:
            key = (row["room"], row["video"])
            video_db, _ = with_footage(db, taught, lambda k, key=key: k != key, motions)
            results[f"video-out {tag}"] += evaluate([row], video_db)
        print(f"room-out databases ({tag}): {', '.join(sizes)} entries")
    for name, res in results.items():
        print()
        print_totals(res, rooms, label=f"[{name}]")


if __name__ == "__main__":
    main()
