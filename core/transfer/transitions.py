"""Where segments meet: held stretches filled, and jumps faded out (inertialisation).

A baked performance is pieces of clips side by side; at a boundary the next
clip starts wherever its own first pose is. Rather than cross-fading two
clips (both would have to run on past the boundary), the jump itself is
faded: the difference between the last frame before and the first frame
after is added to the new clip and decays to nothing over the blend frames,
with a smoothstep, so the motion leaves the old pose as the new clip moves.
Rotations decay about their own axis (:func:`~..rotations.rotation_power`),
the facing along the shorter way round.
"""

import numpy as np

from ..rotations import rotation_power

__all__ = ["fill_holds", "inertialise"]


def _wrapped(angle):
    """Angles to (-π, π]."""
    return np.angle(np.exp(1j * np.asarray(angle, dtype=np.float64)))


def _known(root):
    """bool (n,): frames already given a pose."""
    return np.isfinite(root).all(axis=1)


def fill_holds(deltas, root, facing, holds):
    """Fill held stretches (first, last, still) in place, in order, and return the arrays.

    A ``still`` stretch holds the pose before it (a fall stays lying), or, at
    the start, the pose after it. Any other stretch (``unknown``, a motion with
    no clip) goes from the pose before it to the pose after it, or holds the
    one it has at an end. The bind pose is never keyed: a performance with no
    clip at all is refused before this (see :func:`.timeline.bake_performance`).
    """
    for a, b, still in holds:
        known = _known(root)
        before = a - 1 if a > 0 and known[a - 1] else None
        after_idx = np.flatnonzero(known[b + 1:])
        after = int(b + 1 + after_idx[0]) if after_idx.size else None
        if before is None and after is None:
            continue
        if before is None or after is None or still:
            src = before if before is not None else after
            deltas[a:b + 1], root[a:b + 1], facing[a:b + 1] = deltas[src], root[src], facing[src]
            continue
        w = (np.arange(1, b - a + 2) / (b - a + 2))          # 0 at `before`, 1 at `after`
        step = np.swapaxes(deltas[before], -1, -2) @ deltas[after]
        deltas[a:b + 1] = deltas[before] @ rotation_power(step[None], w[:, None])
        root[a:b + 1] = root[before] + np.outer(w, root[after] - root[before])
        facing[a:b + 1] = facing[before] + w * _wrapped(facing[after] - facing[before])
    return deltas, root, facing


def _fade(blend):
    """Weights (blend,) from near 1 to near 0 (smoothstep), the first frame already moving."""
    x = np.arange(1, blend + 1) / (blend + 1)
    return 1.0 - x * x * (3 - 2 * x)


def inertialise(deltas, root, facing, boundaries, blend, turn_frames=None):
    """Fade the jump at each boundary frame over ``blend`` frames, in place; returns the arrays.

    At boundary ``b`` the rotation from frame b's pose to frame b − 1's (per
    bone), the root's offset (continuing its velocity) and the facing's
    offset are added to frames b … b + blend − 1 with weights decaying from 1.
    The facing fades over at least ``turn_frames`` frames per half turn (a turn
    about on the spot takes a person a moment, not a few frames).
    """
    n = root.shape[0]
    for b in sorted(set(boundaries)):
        if not 0 < b < n:
            continue
        e = min(n, b + blend)
        w = _fade(blend)[:e - b]
        jump = deltas[b - 1] @ np.swapaxes(deltas[b], -1, -2)      # new → old, per bone
        deltas[b:e] = rotation_power(jump[None], w[:, None]) @ deltas[b:e]
        expected = root[b - 1] + (root[b - 1] - root[b - 2] if b >= 2 else 0.0)
        root[b:e] += np.outer(w, expected - root[b])
        turn = _wrapped(facing[b - 1] - facing[b])
        span = max(blend, int(np.ceil(abs(turn) / np.pi * (turn_frames or 0))))
        f = min(n, b + span)
        facing[b:f] += _fade(span)[:f - b] * turn
    return deltas, root, facing
