"""Synthetic capture benchmark (``make bench-capture-synthetic``).

Footage of the bundled avatar with another body (``heavy``), from azimuths
between the ring's cameras (15°, 105°, 195°, 285°) and another elevation
(15°), over a textured room with sensor noise, is captured against a database
built without two motions (``jump``, ``wave_both_hands``). Columns: top-1
accuracy per motion (the motion covering most of the clip's moving frames),
how many clips of known and of left-out motions come back "unknown", and the
ROC AUC of the match distance over its motion's threshold (what the matcher
accepts on) separating known from left-out motions (1.0: a threshold scale
exists that answers "unknown" for every left-out clip and no known one).

Usage: python -m bench.capture_synthetic [--azimuths 15 105 195 285] [--components 0.85]
"""

import argparse
import pathlib
import tempfile

import numpy as np

from eigenmotion.core.avatar.motion_library import MOTIONS  # the basic motions, no variants

LEFT_OUT = ("jump", "wave_both_hands")


def auc(positive, negative):
    """Probability that a known clip's score is below a left-out clip's."""
    pos, neg = np.asarray(positive), np.asarray(negative)
    return float(((pos[:, None] < neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum())
                 / (pos.size * neg.size))


def answer_of(segments, first, last):
    """(motion covering most moving frames, its best distance over threshold).

    ``still`` answers only when nothing else covers a frame: a one-shot motion's
    segment ends where the motion stops moving and its final pose, held, is
    ``still`` (the library fall's last 1.6 s lie on the floor).
    """
    cover = {}
    moving = [s for s in segments if s.motion != "still"
              and min(s.end_frame, last) >= max(s.start_frame, first)]
    for s in moving or segments:
        overlap = max(0, min(s.end_frame, last) - max(s.start_frame, first) + 1)
        if overlap:
            cover.setdefault(s.motion, [0, np.inf])
            cover[s.motion][0] += overlap
            # Distance over the threshold it was judged by: under 1 is accepted.
            score = s.distance / s.threshold if s.threshold > 0 else s.distance
            cover[s.motion][1] = min(cover[s.motion][1], score)
    answer = max(cover, key=lambda m: cover[m][0])
    return answer, cover[answer][1]


def run(azimuths, elevation, mode="both", n_components=None):
    """Results per threshold scheme: ``{"per motion": rows, "one for all": rows}``.

    Each row is ``(motion, azimuth, answer, score)``; "one for all" captures the
    same footage with the database's all-motion threshold for every motion.
    ``n_components`` replaces the build's eigenspace size (None: the default).
    """
    import bpy
    import cv2

    from eigenmotion.addon.services.database_build import BuildOptions, build
    from eigenmotion.core import MotionDatabase
    from eigenmotion.core.footage.service import capture_video
    from tools.avatar_footage import render_avatar_footage

    tmp = pathlib.Path(tempfile.mkdtemp())
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    known = [m for m in MOTIONS if m not in LEFT_OUT]
    sized = {} if n_components is None else {"n_components": n_components}
    report = build(BuildOptions(output=str(tmp / "db.sqlite"), actions=tuple(known),
                                template={"mode": mode}, **sized))
    with MotionDatabase.load(report.path) as db:
        one_for_all = db.threshold
    results = {"per motion": [], "one for all": []}
    for motion in MOTIONS:
        for k, az in enumerate(azimuths):
            video = tmp / f"{motion}_{az:.0f}.avi"
            _, (first, last) = render_avatar_footage(motion, video, az, elevation, seed=k)
            plate = cv2.imread(str(video.with_suffix(".plate.png")))
            for scheme, threshold in (("per motion", None), ("one for all", one_for_all)):
                _, segments, _ = capture_video(str(video), str(report.path), plate=plate,
                                               threshold=threshold)
                results[scheme].append((motion, az, *answer_of(segments, first, last)))
    return results, report


def summarise(results):
    """(top-1 of known clips, unknown left-out, unknown known, n left-out, n known, AUC)."""
    known = [r for r in results if r[0] not in LEFT_OUT]
    out = [r for r in results if r[0] in LEFT_OUT]
    top1 = sum(r[2] == r[0] for r in known) / len(known)
    return (top1, sum(r[2] == "unknown" for r in out), sum(r[2] == "unknown" for r in known),
            len(out), len(known), auc([r[3] for r in known], [r[3] for r in out]))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--azimuths", type=float, nargs="+", default=[15.0, 105.0, 195.0, 285.0])
    parser.add_argument("--elevation", type=float, default=15.0)
    parser.add_argument("--mode", choices=("difference", "overlay", "both"), default="both",
                        help="template mode of the database")
    parser.add_argument("--components", type=float, default=None,
                        help="eigenspace: explained-variance fraction (< 1) or count (default: "
                             "the build's)")
    args = parser.parse_args(argv)
    components = args.components
    if components is not None and components >= 1:
        components = int(components)
    by_scheme, report = run(args.azimuths, args.elevation, args.mode, components)
    results = by_scheme["per motion"]
    print(f"Database: {report.entries} entries of {len(report.motions)} motions "
          f"(left out: {', '.join(LEFT_OUT)}); footage: heavy body, azimuths "
          f"{', '.join(f'{a:g}' for a in args.azimuths)}, elevation {args.elevation:g}°; "
          f"template mode {args.mode}")
    print(f"{'motion':<18} {'clips':>5} {'top-1':>6}  answers")
    print("-" * 60)
    for motion in MOTIONS:
        rows = [r for r in results if r[0] == motion]
        answers = [r[2] for r in rows]
        if motion in LEFT_OUT:
            print(f"{motion:<18} {len(rows):>5} {'(out)':>6}  {', '.join(answers)}")
            continue
        hits = sum(a == motion for a in answers)
        print(f"{motion:<18} {len(rows):>5} {hits / len(rows):6.2f}  {', '.join(answers)}")
    print("-" * 60)
    print(f"{'thresholds':<12} {'top-1':>6} {'unknown left-out':>17} {'unknown known':>14} "
          f"{'ROC AUC':>8}")
    for scheme in ("per motion", "one for all"):
        top1, u_out, u_known, n_out, n_known, area = summarise(by_scheme[scheme])
        print(f"{scheme:<12} {top1:6.2f} {f'{u_out} of {n_out}':>17} "
              f"{f'{u_known} of {n_known}':>14} {area:8.3f}")


if __name__ == "__main__":
    main()
