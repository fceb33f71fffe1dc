"""Where a one-shot motion starts: where the body's centre moves as the clip's does.

Capture's segment boundaries come from windows of a second or more, so a fall
segment may start a few tenths early or late. The footage itself shows when the
person went down: the height of the figure's centre as a share of where it is
while they stand (:func:`.observed.centre_height`). The centre, not the figure's
top: the avatar's fall keeps its arms up, so its outline shrinks late while its
hips are already down, and a person's arms do as they please. A one-shot clip
that moves its own centre (a fall, sitting down, picking something up, bending)
is therefore started where its centre-height profile, played at the rate it will
be keyed at, best matches the one the footage shows (the mean absolute difference
of the two shares), within :data:`ALIGN_SECONDS` of the segment's start.

Where the footage cannot say (no camera, the picture's edge cutting the figure,
too few frames measured; not segments written by hand, which start their clips
where they say), the segment's start is capture's estimate of when the
motion began, and the clip is started so that its own onset — the first frame at
which its centre has moved :data:`ONSET_SHARE` of the way it goes — lands there,
rather than its first frame (the library fall moves its arms for half a second
before its hips go down). A clip whose centre hardly moves (a wave,
covering the head) keeps the segment's start.
"""

import numpy as np

from ..avatar import rig
from ..params import CaptureParams

__all__ = ["ALIGN_SECONDS", "clip_centre_height", "clip_onset", "lined_up_start"]

# How far from its segment's start a one-shot clip may be moved: capture scores a one-shot
# motion from ``onset_fraction`` into each window on, so its segment can start as far as
# the rest of the longest window from where the motion began (0.75 x 2.8 = 2.1 s).
ALIGN_SECONDS = (1.0 - CaptureParams.onset_fraction) * max(CaptureParams.window_seconds)
MIN_CHANGE = 0.2      # a clip whose centre moves by less than this share stays put
MIN_SEEN = 0.5        # share of the compared frames in which the figure must be measured
HOLD_SECONDS = 0.5    # the clip's final pose compared over this much longer (it is held)
ONSET_SHARE = 0.1     # a clip's motion has begun once its centre has moved this share of its change


# Share of the body's mass in each bone's segment (Winter, *Biomechanics and Motor Control
# of Human Movement*, table 4.1, after Dempster): the pelvis, abdomen and thorax are the
# trunk's, the head holds the neck's, the foot the toes'. They sum to 1.
SEGMENT_MASS = {"Hips": 0.142, "Spine": 0.139, "Chest": 0.108, "UpperChest": 0.108,
                "Head": 0.081, "UpperArm.L": 0.028, "UpperArm.R": 0.028,
                "LowerArm.L": 0.016, "LowerArm.R": 0.016, "Hand.L": 0.006, "Hand.R": 0.006,
                "UpperLeg.L": 0.100, "UpperLeg.R": 0.100, "LowerLeg.L": 0.0465,
                "LowerLeg.R": 0.0465, "Foot.L": 0.0145, "Foot.R": 0.0145}


def clip_centre_height(clip):
    """The height (T,) of the avatar's centre of mass over ``clip``, as a share of its
    height at rest.

    Each bone's midpoint weighs its segment's share of the body's mass
    (:data:`SEGMENT_MASS`): the trunk half of it, the arms a tenth, so raised arms
    barely lift it, as they barely lift a silhouette's mean row. Measured from the
    avatar's lowest point, as :func:`.observed.centre_height` measures the figure's
    from its ground contact.
    """
    heads, tails = rig.forward_kinematics(clip.deltas, clip.root)
    rest_heads, rest_tails = rig.rest_arrays()
    weights = np.array([SEGMENT_MASS.get(name, 0.0) for name in rig.BONE_NAMES])

    def height(h, t):
        lowest = np.minimum(h[..., 2], t[..., 2]).min(axis=-1)
        return ((h[..., 2] + t[..., 2]) / 2.0) @ weights - lowest

    return height(heads, tails) / float(height(rest_heads, rest_tails))


def clip_onset(own):
    """First frame of a centre-height profile ``own`` (T,) at which it has moved
    :data:`ONSET_SHARE` of its whole change from its first frame."""
    moved = np.abs(own - own[0])
    return int(np.argmax(moved >= ONSET_SHARE * (own.max() - own.min())))


def lined_up_start(clip, step, seen, start, earliest, latest, fps):
    """The footage frame to start ``clip`` at, in ``earliest .. latest``.

    Parameters
    ----------
    clip : MotionClip
        The one-shot clip (its moving part).
    step : float
        Clip frames a footage frame (the rate it is keyed at).
    seen : ndarray, shape (n,) or None
        The figure's centre height per performance frame (:func:`.observed.centre_height`;
        NaN where not measured), or None when the segments are not from footage (a
        script: the clip starts at its segment's start).
    start : int
        The segment's start: where the clip's onset lands when the footage cannot say.
    earliest, latest : int
        The range the start may be moved within.
    fps : float
        The footage's frame rate.

    Returns
    -------
    int
    """
    own = clip_centre_height(clip)
    if own.max() - own.min() < MIN_CHANGE or seen is None:
        return start
    frames = int(np.ceil((clip.n_frames - 1) / step)) + 1
    unseen = max(0, earliest, min(latest, start - int(round(clip_onset(own) / step))))
    profile = np.interp(np.arange(frames) * step, np.arange(clip.n_frames), own)
    profile = np.concatenate([profile, np.full(int(HOLD_SECONDS * fps), own[-1])])
    best, best_cost = unseen, np.inf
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
