"""Feet on the floor that stay put while they carry the weight (issue 16, item 5).

A target's root follows the footage's path at the footage's cadence, so a
clip's stride need not match the person's step: a standing foot would slide.
Each stretch of frames where the avatar's sole of one foot rests on the
floor (a stance) is pinned instead: the ankle is held where the unpinned
motion has it in the middle of the stance, and the leg reaches it by
two-bone IK (thigh and shin turned in the leg's own bending plane, the knee
on the side it was; the foot keeps its orientation, so it stays flat). The
pin eases in and out over :data:`EASE_FRAMES` at the stance's ends. Where a
pin is beyond the leg's reach (a step longer than the clip's), the hips come
down until it is not (by at most :data:`MAX_DROP` of the leg), as a person's
do in a long stride, and both feet stay where they were; a pin still out of
reach is approached as near as the straight leg allows.
"""

import numpy as np

from ..avatar import rig
from ..rotations import rotation_between, unit

__all__ = ["stances", "lock_stance_feet", "stance_slip", "STANCE_HEIGHT"]

STANCE_HEIGHT = 0.02   # metres (avatar): a sole this near the floor bears weight
MIN_STANCE = 3         # frames: shorter contacts are a toe brushing the floor
EASE_FRAMES = 3
REACH = 0.995          # of the leg's full length: a pinned leg is never quite locked straight
MAX_DROP = 0.1         # of the leg's length: the hips come down no further for a pin
_SIDE_PROBES = {s: [k for k, p in enumerate(rig.PROBES[:rig.FOOT_PROBES]) if p[0].endswith(s)]
                for s in (".L", ".R")}


def stances(deltas, root):
    """{side "L"/"R": list of (first, last) frames} where the avatar's sole of that foot rests
    on the floor, from its motion (deltas, root as :class:`~..avatar.motion_library.MotionClip`)."""
    heads, tails = rig.forward_kinematics(deltas, root)
    pts, radii = rig.probe_points(deltas, heads, tails)
    out = {}
    for side, probes in _SIDE_PROBES.items():
        low = (pts[:, probes, 2] - radii[probes]).min(axis=1) < STANCE_HEIGHT
        edges = np.flatnonzero(np.diff(np.concatenate([[0], low.astype(int), [0]])))
        out[side[1]] = [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])
                        if b - a >= MIN_STANCE]
    return out


def _weights(a, b, n):
    """Pin weight (n,) for a stance a..b: 1 inside, easing to 0 over EASE_FRAMES outside."""
    w = np.zeros(n)
    w[a:b + 1] = 1.0
    for k in range(1, EASE_FRAMES + 1):
        x = 1.0 - k / (EASE_FRAMES + 1)
        ease = x * x * (3 - 2 * x)
        for f in (a - k, b + k):
            if 0 <= f < n:
                w[f] = max(w[f], ease)
    return w


def lock_stance_feet(joints_of, rot, offset, legs, contacts, soles_of=None):
    """Pin each stance foot by two-bone IK; turns ``rot`` and lowers ``offset`` in place.

    Parameters
    ----------
    joints_of : callable(rot) -> ndarray (T, n, 3)
        World joint positions of the target posed by ``rot`` and the root ``offset``.
    rot : ndarray, shape (T, n, 3, 3)
        World-delta rotations of the target's bones.
    offset : ndarray, shape (T, 3)
        The root's offset, which ``joints_of`` reads: lowered where a pinned foot is out
        of the straight leg's reach (a longer step than the clip's lowers the hips).
    legs : dict
        Side → (thigh, shin, foot) target bone indices.
    contacts : dict
        Side → list of (first, last) stance frames (:func:`stances`).
    soles_of : callable(side, rot, joints) -> ndarray (T, k, 3), optional
        Posed points of that foot's sole (its skin); without, the ankle stands in.
    """
    joints = joints_of(rot)
    goals = {}
    drop = np.zeros(rot.shape[0])
    for side, (thigh, shin, foot) in legs.items():
        sole = soles_of(side, rot, joints) if soles_of is not None else None
        goal, use = _pins(joints[:, foot], joints[:, foot, None] if sole is None else sole,
                          contacts.get(side, ()))
        goals[side] = (goal, use)
        length = (np.linalg.norm(joints[:, shin] - joints[:, thigh], axis=1)
                  + np.linalg.norm(joints[:, foot] - joints[:, shin], axis=1))
        need = _drop_to_reach(joints[:, thigh], goal, length * REACH)
        drop = np.maximum(drop, np.where(use, np.minimum(need, MAX_DROP * length), 0.0))
    if drop.any():
        # Spread each dip over a few frames so the hips do not jolt down and up; the feet
        # stay where they were (a swinging foot must not go through the floor).
        wide = np.max([np.roll(drop, k) for k in range(-2, 3)], axis=0)
        drop = np.convolve(wide, np.array([1, 2, 3, 2, 1]) / 9.0, mode="same")
        offset[:, 2] -= drop
        joints = joints_of(rot)
    for side, (goal, use) in goals.items():
        _reach(rot, joints, *legs[side], goal, use | (drop > 0))
    return rot


def _pins(ankle, sole, spans):
    """(goal (T, 3), frames with a pin) for one foot's ankle.

    Over a stance the sole does not slip: frame to frame, the sole point lowest
    now does not move over the floor, so the ankle is shifted by the opposite
    of that point's travel (the foot still rolls from heel to toe). The shift is
    zero in mid-stance, so the foot lands about where the motion puts it, and it
    eases in and out at the stance's ends.
    """
    n = ankle.shape[0]
    shift, weight = np.zeros((n, 3)), np.zeros(n)
    for a, b in spans:
        step = np.zeros((b - a + 1, 3))
        for t in range(a, b):
            k = int(np.argmin(sole[t, :, 2]))
            step[t - a + 1, :2] = step[t - a, :2] - (sole[t + 1, k, :2] - sole[t, k, :2])
        step -= step[(b - a) // 2]
        w = _weights(a, b, n)
        span = np.clip(np.arange(n), a, b) - a      # ease frames hold the end shifts
        stronger = w > weight
        shift[stronger] = step[span[stronger]]
        weight = np.maximum(weight, w)
    return ankle + weight[:, None] * shift, weight > 0


def _drop_to_reach(hip, goal, reach):
    """How far (T,) the hip must come down for ``goal`` to be ``reach`` from it (0 if it is)."""
    horizontal = np.linalg.norm((goal - hip)[:, :2], axis=1)
    height = hip[:, 2] - goal[:, 2]
    far = np.linalg.norm(goal - hip, axis=1) > reach
    with np.errstate(invalid="ignore"):
        need = height - np.sqrt(np.maximum(reach ** 2 - horizontal ** 2, 0.0))
    return np.where(far & (horizontal < reach), np.maximum(need, 0.0), 0.0)


def _reach(rot, joints, thigh, shin, foot, goal, use):
    """Two-bone IK on the frames ``use``: turn thigh and shin so the ankle is at ``goal``."""
    hip, knee, ankle = joints[use, thigh], joints[use, shin], joints[use, foot]
    a = np.linalg.norm(knee - hip, axis=1)
    b = np.linalg.norm(ankle - knee, axis=1)
    to_goal = goal[use] - hip
    d = np.clip(np.linalg.norm(to_goal, axis=1), np.abs(a - b) + 1e-6, (a + b) * REACH)
    u = unit(to_goal)
    # The knee stays on its own side of the hip-to-ankle line (its bending plane).
    side = (knee - hip) - np.einsum("ti,ti->t", knee - hip, u)[:, None] * u
    bent = np.linalg.norm(side, axis=1) > 1e-6 * a
    if not bent.all():   # a straight leg has no plane of its own: the nearest bent frame's
        idx = np.arange(len(bent))
        near = np.flatnonzero(bent)
        src = near[np.abs(idx[:, None] - near[None]).argmin(axis=1)] if near.size else idx
        side = np.where(bent[:, None], side, side[src] if near.size else np.cross(u, [0.0, 0.0, 1.0]))
    v = unit(side - np.einsum("ti,ti->t", side, u)[:, None] * u)
    cos_hip = np.clip((a * a + d * d - b * b) / (2 * a * d), -1.0, 1.0)
    new_knee = hip + a[:, None] * (cos_hip[:, None] * u + np.sqrt(1 - cos_hip ** 2)[:, None] * v)
    new_ankle = hip + d[:, None] * u
    turn_thigh = rotation_between(unit(knee - hip), unit(new_knee - hip))
    turn_shin = rotation_between(unit(ankle - knee), unit(new_ankle - new_knee))
    rot[use, thigh] = turn_thigh @ rot[use, thigh]
    rot[use, shin] = turn_shin @ rot[use, shin]


def stance_slip(sole, spans):
    """(metres slipped, frames) over the inner frames of stances (the ease frames left out):
    frame to frame, how far the sole point lowest at the first frame moves over the floor.
    ``sole``: posed sole points (T, k, 3) of one foot (or its ankle, (T, 1, 3))."""
    slipped, frames = 0.0, 0
    for a, b in spans:
        for t in range(a + EASE_FRAMES, b - EASE_FRAMES):
            k = int(np.argmin(sole[t, :, 2]))
            slipped += float(np.linalg.norm(sole[t + 1, k, :2] - sole[t, k, :2]))
            frames += 1
    return slipped, frames
