"""How a keyed performance compares with the truth of a scripted take (``bench/keyed``,
``make demo``): the hips' floor path, speed, cadence, facing, when a fall is keyed, the
largest frame-to-frame turn, bind-pose frames, and what the old keying (the library clip
stretched over the segment) gave. A developer helper, not shipped.
"""

import numpy as np

from eigenmotion.core.avatar.motion_library import build_clip, loops
from eigenmotion.core.rotations import matrix_to_quaternion
from eigenmotion.core.transfer.performer import follow_performer

__all__ = ["turns", "old_keying", "score_take"]


def turns(deltas):
    """Largest rotation of any bone from one frame to the next (degrees)."""
    q = matrix_to_quaternion(deltas)
    dots = np.clip(np.abs((q[1:] * q[:-1]).sum(-1)), 0.0, 1.0)
    return float(np.degrees(2 * np.arccos(dots)).max()) if len(q) > 1 else 0.0


def old_keying(segments, fps):
    """(speed m/s, steps/s) the stretched library clip gave cyclic segments (frame-weighted)."""
    speeds, cadences, weights = [], [], []
    for s in segments:
        if not (s.accepted and loops(s.motion)):
            continue
        clip = build_clip(s.motion)
        seconds = (s.end_frame - s.start_frame + 1) / fps
        speeds.append(np.linalg.norm(clip.root[-1, :2] - clip.root[0, :2]) / seconds)
        cadences.append(clip.spec.steps / seconds)
        weights.append(seconds)
    if not weights:
        return float("nan"), float("nan")
    return float(np.average(speeds, weights=weights)), float(np.average(cadences, weights=weights))


def _cadence(timing, first, last):
    """Frame-weighted steps/s of the keyed gait segments overlapping first..last, and sources."""
    rows = [t for t in timing if t["steps_per_second"] and t["last"] >= first and t["first"] <= last]
    if not rows:
        return float("nan"), "-"
    w = [min(t["last"], last) - max(t["first"], first) + 1 for t in rows]
    return (float(np.average([t["steps_per_second"] for t in rows], weights=w)),
            "/".join(sorted({t["cadence"] for t in rows})))


DROP = 0.1   # metres the hips come down by when a fall has begun


def drop_frame(performance, clip):
    """The frame the hips first come :data:`DROP` down from where they were when the clip of
    ``clip`` (a ``performance.timing`` entry) started, or None: a fall's onset, counted from
    its own clip so that a gait whose hips sit lower (a run) before it is not the fall."""
    z = performance.root[clip["start"]:, 2]
    low = np.flatnonzero(z < z[0] - DROP)
    return clip["start"] + int(low[0]) if low.size else None


def keyed_drop(perf, true):
    """Frames from the scripted fall's :func:`drop_frame` to the keyed fall's (None without
    a keyed fall, or one whose hips never come that far down): the keyed fall's onset error."""
    def drop(performance):
        falls = [t for t in performance.timing if t["motion"] == "fall"]
        return drop_frame(performance, falls[0]) if falls else None
    keyed, scripted = drop(perf), drop(true)
    return None if keyed is None or scripted is None else keyed - scripted


def score_take(truth, doc, segments, fps, params):
    """One row of the scripted-take table."""
    followed = follow_performer(doc, segments, params=params)
    perf, true = followed.performance, truth["performance"]
    error = np.linalg.norm(perf.root[:, :2] - true.root[:, :2], axis=1)
    distance = np.linalg.norm(true.root[:, :2], axis=1)
    travel = [s for s in truth["segments"] if loops(s.motion)]
    a, b = travel[0].start_frame + 5, travel[-1].end_frame - 5     # away from the ends
    speed = lambda root: np.linalg.norm(np.diff(root[a:b + 1, :2], axis=0), axis=1).sum() / ((b - a) / fps)  # noqa: E731
    facing = np.degrees(np.abs(np.angle(np.exp(1j * (perf.facing[a:b + 1] - true.facing[a:b + 1])))))
    cadence, source = _cadence(perf.timing, a, b)
    true_cadence, _ = _cadence(true.timing, a, b)
    fall = [s for s in truth["segments"] if s.motion == "fall"]
    keyed_falls = [t for t in perf.keyed if t[0] == "fall"]
    onset = keyed_drop(perf, true) if fall and keyed_falls else None
    cam = followed.camera
    return {"performance": perf, "camera": cam, "note": followed.note, "lens": followed.lens,
            "path_median": float(np.median(error)),
            "path_p90": float(np.percentile(error, 90)),
            "path_share": float(np.median(error / distance)),
            "speed": speed(perf.root) / speed(true.root), "facing": float(np.median(facing)),
            "cadence": cadence / true_cadence, "source": source,
            "fall_onset": onset, "fall_missing": bool(fall) and not keyed_falls,
            "pop": turns(perf.deltas), "true_pop": turns(true.deltas),
            "bind": int(np.all(np.abs(perf.deltas - np.eye(3)) < 1e-9, axis=(1, 2, 3)).sum()),
            "old": old_keying(segments, fps),
            "true_speed": speed(true.root), "true_cadence": true_cadence}
