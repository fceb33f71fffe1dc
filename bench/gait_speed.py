"""How fast the walk and run segments move on the floor (a study for issue 15).

For every ``walk`` or ``run`` segment capture answers, the person's speed on the floor.
It is read through the camera that keying fits, with the lens keying chooses (the
room's edges where they pin one, else the default). The speed is the
median distance covered over 1 s spans whose ends both have the feet on the floor
(:func:`~eigenmotion.core.transfer.observed.on_floor`). The study
asks whether the gait's Froude number could tell a walk from a run; the answer is in
``docs/benchmarks.md``. Runs on Le2i (both rooms) or the cached renders of
``bench/capture_rendered`` (with their plates).

    python -m bench.gait_speed le2i
    python -m bench.gait_speed rendered
"""

import argparse
import csv

import numpy as np

from bench import keyed
from eigenmotion.core import MotionDatabase
from eigenmotion.core.errors import InputError
from eigenmotion.core.footage.service import capture_video
from eigenmotion.core.footage.track import PersonTrack
from eigenmotion.core.transfer import observed
from eigenmotion.core.transfer.performer import follow_performer

GAITS = ("walk", "run")


def segment_speeds(doc, segments):
    """(motion, first, last, m/s or None) of each gait segment of one capture."""
    try:
        camera = follow_performer(doc, segments).camera
    except InputError:
        return []
    gaits = [s for s in segments if s.motion in GAITS]
    if camera is None:
        return [(s.motion, s.start_frame, s.end_frame, None) for s in gaits]
    fps, track = float(doc["fps"]), PersonTrack.from_json(doc["track"])
    seen = observed.on_floor(camera, track)
    path, span = observed.floor_path(camera, track, fps), int(round(fps))
    out = []
    for s in gaits:
        a, b = max(0, s.start_frame - track.first), min(track.n_frames - 1, s.end_frame - track.first)
        covered = [np.linalg.norm(path[i + span] - path[i]) for i in range(a, b - span + 1)
                   if seen[i] and seen[i + span]]
        out.append((s.motion, s.start_frame, s.end_frame,
                    float(np.median(covered)) if len(covered) >= 3 else None))
    return out


def le2i_captures(db):
    with open(keyed.LE2I / "labels.csv") as fh:
        for row in csv.DictReader(fh):
            doc, segments, _ = capture_video(str(keyed.LE2I / row["room"] / "Videos" / row["video"]), db)
            yield f"{row['room']} {row['video']}", doc, segments


def rendered_captures(db):
    import cv2

    from bench.capture_rendered import rendered_clips

    for label, _, _, room, video, plate, _ in rendered_clips():
        if label in (*GAITS, "daily"):
            doc, segments, _ = capture_video(str(video), db, plate=cv2.imread(str(plate)))
            yield f"{label} {room.resolution[0]}x{room.resolution[1]}", doc, segments


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("footage", choices=("le2i", "rendered"))
    args = parser.parse_args(argv)
    db = MotionDatabase.load(str(keyed.ROOT / "build/demo/library.sqlite"))
    captures = le2i_captures(db) if args.footage == "le2i" else rendered_captures(db)
    print(f"{'clip':<34} {'answer':<6} {'frames':>9}  m/s")
    for name, doc, segments in captures:
        for motion, first, last, speed in segment_speeds(doc, segments):
            shown = "-" if speed is None else f"{speed:.2f}"
            print(f"{name:<34} {motion:<6} {first:>4}-{last:<4}  {shown}", flush=True)


if __name__ == "__main__":
    main()
