"""Synthetic capture benchmark (``make bench-capture-synthetic``).

Footage of the bundled avatar with another body (``heavy``), from azimuths
between the ring's cameras (15°, 105°, 195°, 285°) and another elevation
(15°), over a textured room with sensor noise, is captured against a database
built without two motions (``jump``, ``wave_both_hands``). Columns: top-1
accuracy per motion (the motion covering most of the clip's moving frames),
and the ROC AUC of the match distance separating known from left-out motions
(1.0: a threshold exists that answers "unknown" for every left-out clip).

Usage: python -m bench.capture_synthetic [--azimuths 15 105 195 285]
"""

import argparse
import pathlib
import tempfile

import numpy as np

from eigenmotion.core.motion_library import MOTION_IDS

LEFT_OUT = ("jump", "wave_both_hands")


def auc(positive, negative):
    """Probability that a known clip's distance is below a left-out clip's."""
    pos, neg = np.asarray(positive), np.asarray(negative)
    return float(((pos[:, None] < neg[None, :]).sum() + 0.5 * (pos[:, None] == neg[None, :]).sum())
                 / (pos.size * neg.size))


def run(azimuths, elevation, mode="both"):
    import bpy
    import cv2

    from eigenmotion.addon.database_build import BuildOptions, build
    from eigenmotion.addon.synthetic_footage import render_avatar_footage
    from eigenmotion.core.capture_service import capture_video

    tmp = pathlib.Path(tempfile.mkdtemp())
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    known = [m for m in MOTION_IDS if m not in LEFT_OUT]
    report = build(BuildOptions(output=str(tmp / "db.sqlite"), actions=tuple(known),
                                template={"mode": mode}))
    results = []
    for motion in MOTION_IDS:
        for k, az in enumerate(azimuths):
            video = tmp / f"{motion}_{az:.0f}.avi"
            _, (first, last) = render_avatar_footage(motion, video, az, elevation, seed=k)
            plate = cv2.imread(str(video.with_suffix(".plate.png")))
            _, segments, _ = capture_video(str(video), str(report.path), plate=plate)
            cover = {}
            for s in segments:
                overlap = max(0, min(s.end_frame, last) - max(s.start_frame, first) + 1)
                if overlap:
                    cover.setdefault(s.motion, [0, np.inf])
                    cover[s.motion][0] += overlap
                    cover[s.motion][1] = min(cover[s.motion][1], s.distance)
            answer = max(cover, key=lambda m: cover[m][0])
            results.append((motion, az, answer, cover[answer][1]))
    return results, report


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--azimuths", type=float, nargs="+", default=[15.0, 105.0, 195.0, 285.0])
    parser.add_argument("--elevation", type=float, default=15.0)
    parser.add_argument("--mode", choices=("difference", "overlay", "both"), default="both",
                        help="template mode of the database")
    args = parser.parse_args(argv)
    results, report = run(args.azimuths, args.elevation, args.mode)
    print(f"Database: {report.entries} entries of {len(report.motions)} motions "
          f"(left out: {', '.join(LEFT_OUT)}); footage: heavy body, azimuths "
          f"{', '.join(f'{a:g}' for a in args.azimuths)}, elevation {args.elevation:g}°; "
          f"template mode {args.mode}")
    print(f"{'motion':<18} {'clips':>5} {'top-1':>6}  answers")
    print("-" * 60)
    correct = total = 0
    for motion in MOTION_IDS:
        rows = [r for r in results if r[0] == motion]
        answers = [r[2] for r in rows]
        if motion in LEFT_OUT:
            print(f"{motion:<18} {len(rows):>5} {'(out)':>6}  {', '.join(answers)}")
            continue
        hits = sum(a == motion for a in answers)
        correct += hits
        total += len(rows)
        print(f"{motion:<18} {len(rows):>5} {hits / len(rows):6.2f}  {', '.join(answers)}")
    pos = [r[3] for r in results if r[0] not in LEFT_OUT]
    neg = [r[3] for r in results if r[0] in LEFT_OUT]
    print("-" * 60)
    print(f"{'known motions':<18} {total:>5} {correct / total:6.2f}")
    print(f"ROC AUC known vs left-out distance: {auc(pos, neg):.3f}")


if __name__ == "__main__":
    main()
