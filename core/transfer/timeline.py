"""Segments → one continuous avatar motion over the footage's frames.

Each segment's library clip is time-warped onto the segment's frames (start
pose on its first frame, end pose on its last) — for a one-shot motion, the
part of it that moves (:func:`~..avatar.motion_library.active_part`: a fall
without the lying at its end, which the ``still`` segment after it holds);
``still`` and ``unknown`` segments hold the pose reached so far. The root path is chained so the
character carries on from where the previous segment left it.
"""

import numpy as np

from ..avatar import rig
from ..avatar.motion_library import MOTION_IDS, active_part, build_clip
from ..errors import InputError
from ..rotations import continuous_sign, matrix_to_quaternion, quaternion_to_matrix

__all__ = ["warp_clip", "library_clip", "bake_segments"]


def warp_clip(deltas, root, n_out):
    """Resample a clip (T frames) onto ``n_out`` frames, first and last poses kept.

    Rotations are interpolated as sign-aligned, renormalised quaternions.
    """
    if n_out < 1:
        raise InputError(f"cannot warp a clip onto {n_out} frames")
    T = deltas.shape[0]
    pos = np.linspace(0.0, T - 1, n_out) if n_out > 1 else np.zeros(1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, T - 1)
    f = (pos - lo)[:, None, None]
    q = continuous_sign(matrix_to_quaternion(deltas))
    qi = q[lo] * (1 - f) + q[hi] * f
    qi /= np.linalg.norm(qi, axis=-1, keepdims=True)
    ri = root[lo] * (1 - f[:, :, 0]) + root[hi] * f[:, :, 0]
    return quaternion_to_matrix(qi), ri


def library_clip(segment):
    """The library clip of an accepted segment's motion, or None (the default resolver)."""
    if segment.accepted and segment.motion in MOTION_IDS:
        return build_clip(segment.motion)
    return None


def bake_segments(segments, n_frames, first_frame=0, clip_for=library_clip):
    """Avatar motion for frames ``first_frame .. first_frame + n_frames - 1``.

    Parameters
    ----------
    segments : sequence of Segment
        From :class:`~.capture.CaptureAnalyzer`; segments without a clip
        (``still``, ``unknown``, motions with no 3D action) hold the last pose.
    n_frames : int
    clip_for : callable(Segment) -> MotionClip or None
        The 3D motion to key for a segment (default: the library clip of its motion).

    Returns
    -------
    deltas : ndarray, shape (n_frames, n_bones, 3, 3)
    root : ndarray, shape (n_frames, 3)
    keyed : list of (motion, start, end)
        The segments that were keyed with a library clip.
    """
    pose = np.broadcast_to(np.eye(3), (len(rig.BONES), 3, 3)).copy()  # the rest pose
    deltas = np.empty((n_frames,) + pose.shape)
    root = np.zeros((n_frames, 3))
    carry = np.zeros(3)   # horizontal position reached so far
    height = 0.0
    keyed = []
    for seg in segments:
        a = max(seg.start_frame - first_frame, 0)
        b = min(seg.end_frame - first_frame, n_frames - 1)
        if b < a:
            continue
        clip = clip_for(seg)
        if clip is not None:
            clip = active_part(clip)
            d, r = warp_clip(clip.deltas, clip.root, b - a + 1)
            r = r - [r[0, 0], r[0, 1], 0.0] + [carry[0], carry[1], 0.0]
            deltas[a:b + 1], root[a:b + 1] = d, r
            pose, carry, height = d[-1], r[-1].copy(), r[-1, 2]
            keyed.append((seg.motion, seg.start_frame, seg.end_frame))
        else:
            deltas[a:b + 1] = pose
            root[a:b + 1] = [carry[0], carry[1], height]
    return deltas, root, keyed
