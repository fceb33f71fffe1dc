"""Capture benchmark on real footage: Le2i falls (``make bench-capture``).

Every video of ``../shared/data/le2i`` goes through the capture pipeline
(silhouettes → windows → segments) with the default database, which holds no
footage. A detected ``fall`` segment overlapping a labelled fall window
(± 0.5 s) is a hit; any other ``fall`` segment is a false alarm. Also: onset
error (first frame of the hit segment − labelled start; the mean and the median
of its size), the median offset error (last frame of the hit segment − labelled
end), "fall len" (the hit segment's length over the labelled fall's, median),
the share of frames answered ``unknown``, what the no-fall clips are called,
and the real-time factor from video file to segments. A second
table runs the same database with its one all-motion threshold instead of
each motion's own (what databases did before per-motion thresholds).

Usage: python -m bench.capture [--db build/demo/library.sqlite] [--rooms Coffee_room_01 Home_02]
"""

import argparse
import csv
import statistics
import time

import cv2

from eigenmotion.core import MotionDatabase
from eigenmotion.core.footage.service import capture_video
from tools.package_alias import ROOT

LE2I = ROOT.parent / "shared" / "data" / "le2i"


def evaluate(rows, db, tolerance_s=0.5, threshold=None):
    """Per-video results; ``threshold`` overrides the database's (every motion)."""
    out = []
    for row in rows:
        video = LE2I / row["room"] / "Videos" / row["video"]
        fps = float(row["fps"])
        t0 = time.perf_counter()
        doc, segments, _ = capture_video(str(video), db, threshold=threshold)
        seconds = time.perf_counter() - t0
        falls = [s for s in segments if s.motion == "fall"]
        hit = fa = 0
        onset = offset = stretch = None
        if row["label"] == "fall":
            tol = tolerance_s * fps
            a, b = int(row["fall_start_frame"]) - 1 - tol, int(row["fall_end_frame"]) - 1 + tol
            hits = [s for s in falls if s.start_frame <= b and s.end_frame >= a]
            hit = int(bool(hits))
            fa = len(falls) - len(hits)
            if hits:
                onset = hits[0].start_frame - (int(row["fall_start_frame"]) - 1)
                offset = hits[0].end_frame - (int(row["fall_end_frame"]) - 1)
                stretch = ((hits[0].end_frame - hits[0].start_frame + 1)
                           / (int(row["fall_end_frame"]) - int(row["fall_start_frame"]) + 1))
        else:
            fa = len(falls)
        motions = sorted({s.motion for s in segments})
        unknown = sum(s.end_frame - s.start_frame + 1 for s in segments if s.motion == "unknown")
        out.append({"room": row["room"], "video": row["video"], "label": row["label"],
                    "hit": hit, "false_alarms": fa, "onset": onset, "offset": offset,
                    "stretch": stretch,
                    "frames": doc["frame_count"], "unknown_frames": unknown,
                    "rtf": doc["frame_count"] / fps / seconds, "motions": motions})
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", default=str(ROOT / "build" / "demo" / "library.sqlite"),
                        help="motion database (make demo builds the default one)")
    parser.add_argument("--rooms", nargs="+", default=["Coffee_room_01", "Home_02"])
    parser.add_argument("--quiet", action="store_true", help="totals only")
    args = parser.parse_args(argv)
    cv2.setNumThreads(1)  # the real-time target is for one core (make bench-capture pins the process)
    if not LE2I.is_dir():
        raise SystemExit(f"Le2i data not found at {LE2I}")
    with open(LE2I / "labels.csv") as fh:
        rows = [r for r in csv.DictReader(fh) if r["room"] in args.rooms]
    db = MotionDatabase.load(args.db)
    results = evaluate(rows, db)
    if not args.quiet:
        print(f"{'room':<15} {'video':<16} {'label':<8} {'hit':>3} {'FA':>3} {'onset':>6} "
              f"{'RTF':>6}  motions")
        for r in results:
            onset = "" if r["onset"] is None else f"{r['onset']:+d}"
            print(f"{r['room']:<15} {r['video']:<16} {r['label']:<8} {r['hit']:>3} "
                  f"{r['false_alarms']:>3} {onset:>6} {r['rtf']:6.1f}  {','.join(r['motions'])}")
    print()
    print_totals(results, args.rooms)
    if db.motion_thresholds and db.threshold is not None:
        print()
        print(f"Same database, one threshold for every motion ({db.threshold:.4f}):")
        print_totals(evaluate(rows, db, threshold=db.threshold), args.rooms)


def f1_scores(results):
    """(tp, fp, fn, precision, recall, F1) of fall events over evaluated videos."""
    falls = sum(r["label"] == "fall" for r in results)
    tp = sum(r["hit"] for r in results)
    fp = sum(r["false_alarms"] for r in results)
    p = tp / (tp + fp) if tp + fp else 0.0
    rec = tp / falls if falls else 0.0
    return tp, fp, falls - tp, p, rec, (2 * p * rec / (p + rec) if p + rec else 0.0)


def print_totals(results, rooms, label="room"):
    w = max(15, len(label))
    print(f"{label:<{w}} {'videos':>6} {'falls':>5} {'TP':>4} {'FP':>4} {'FN':>4} "
          f"{'precision':>9} {'recall':>7} {'F1':>6} {'|onset| fr':>10} {'median':>6} "
          f"{'|offset|':>8} {'fall len':>8} {'unknown':>7} {'RTF':>6}")
    for room in list(rooms) + ["all"]:
        rs = [r for r in results if room == "all" or r["room"] == room]
        tp, fp, fn, p, rec, f1 = f1_scores(rs)
        onsets = sorted(abs(r["onset"]) for r in rs if r["onset"] is not None)
        mean_onset = sum(onsets) / len(onsets) if onsets else float("nan")
        median = statistics.median(onsets) if onsets else float("nan")
        rtf = sum(r["rtf"] for r in rs) / len(rs)
        offsets = [abs(r["offset"]) for r in rs if r["offset"] is not None]
        offset = statistics.median(offsets) if offsets else float("nan")
        stretches = [r["stretch"] for r in rs if r["stretch"] is not None]
        stretch = statistics.median(stretches) if stretches else float("nan")
        unknown = sum(r["unknown_frames"] for r in rs) / sum(r["frames"] for r in rs)
        print(f"{room:<{w}} {len(rs):>6} {tp + fn:>5} {tp:>4} {fp:>4} {fn:>4} {p:9.3f} {rec:7.3f} "
              f"{f1:6.3f} {mean_onset:10.1f} {median:6.1f} {offset:8.1f} {stretch:7.2f}× "
              f"{unknown:7.1%} "
              f"{rtf:6.1f}")


if __name__ == "__main__":
    main()
