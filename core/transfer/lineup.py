"""Where a one-shot motion starts: where the figure's height changes as the clip's does.

Capture's segment boundaries come from windows of a second or more, so a fall
segment may start a few tenths early or late. The footage itself shows when the
person went down: the figure's height as a share of a person standing there
(:func:`.observed.stature`). A one-shot clip that changes its own height (a fall,
sitting down, picking something up, bending) is therefore started where its
height profile, played at the rate it will be keyed at, best matches the one the
footage shows (the mean absolute difference of the two height shares), within
:data:`ALIGN_SECONDS` of the segment's start. A clip
whose height hardly changes (a wave, covering the head) or footage that rarely
shows the whole figure keeps the segment's start.
"""

import numpy as np

from ..avatar import rig

__all__ = ["ALIGN_SECONDS", "clip_stature", "lined_up_start"]

ALIGN_SECONDS = 1.0   # how far from its segment's start a one-shot clip may be moved
MIN_CHANGE = 0.2      # a clip whose height changes by less than this share stays put
MIN_SEEN = 0.5        # share of the compared frames in which the figure must be measured
HOLD_SECONDS = 0.5    # the clip's final pose compared over this much longer (it is held)


def clip_stature(clip):
    """The avatar's height (T,) over ``clip``, as a share of its height standing at rest."""
    heads, tails = rig.forward_kinematics(clip.deltas, clip.root)
    z = np.concatenate([heads[..., 2], tails[..., 2]], axis=1)
    rest_heads, rest_tails = rig.rest_arrays()
    rest = np.concatenate([rest_heads[:, 2], rest_tails[:, 2]])
    return (z.max(axis=1) - z.min(axis=1)) / (rest.max() - rest.min())


def lined_up_start(clip, step, seen, start, earliest, latest, fps):
    """The footage frame to start ``clip`` at, in ``earliest .. latest``.

    Parameters
    ----------
    clip : MotionClip
        The one-shot clip (its moving part).
    step : float
        Clip frames a footage frame (the rate it is keyed at).
    seen : ndarray, shape (n,)
        The figure's height share per performance frame (NaN where not measured).
    start : int
        The segment's start, kept when nothing better is seen.
    earliest, latest : int
        The range the start may be moved within.
    fps : float
        The footage's frame rate.

    Returns
    -------
    int
    """
    own = clip_stature(clip)
    if own.max() - own.min() < MIN_CHANGE or seen is None:
        return start
    frames = int(np.ceil((clip.n_frames - 1) / step)) + 1
    profile = np.interp(np.arange(frames) * step, np.arange(clip.n_frames), own)
    profile = np.concatenate([profile, np.full(int(HOLD_SECONDS * fps), own[-1])])
    best, best_cost = start, np.inf
    for candidate in range(max(0, earliest), latest + 1):
        window = seen[candidate:candidate + profile.size]
        ok = np.isfinite(window)
        if window.size < frames or ok.mean() < MIN_SEEN:
            continue
        cost = float(np.mean(np.abs(window[ok] - profile[:window.size][ok])))
        if cost < best_cost - 1e-12 or (abs(cost - best_cost) <= 1e-12
                                        and abs(candidate - start) < abs(best - start)):
            best, best_cost = candidate, cost
    return best
