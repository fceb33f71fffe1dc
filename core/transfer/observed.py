"""What the footage says about how the performer moved: path, speed, heading, cadence,
and how high their body's centre is.

All of it comes from the person track (:mod:`..footage.track`) and the fitted
camera (:mod:`.footage_camera`), so it is measured, not taken from the
library clip: where the person went (the ground contact met with the floor,
smoothed), how fast and which way (the path's velocity), and how many steps
a second (the lower legs' spread opens and closes once a step, so its
autocorrelation peaks at the step period).
"""

import numpy as np

from .footage_camera import UPRIGHT_SHARE

__all__ = ["smoothed", "filled", "floor_path", "on_floor", "centre_height", "velocity",
           "heading", "step_rate"]

SMOOTH_SECONDS = 0.25     # the path's smoothing (1 sd): well under a step, over the pixel jitter
HEADING_SECONDS = 0.5     # the heading's (1 sd): the ground contact hops from foot to foot
STEP_SECONDS = (0.25, 1.0)  # step periods a person walks or runs at (4 to 1 steps a second)
MIN_PERIODICITY = 0.3     # autocorrelation at the step period below which no cadence is read
SUBHARMONIC_SHARE = 0.8   # a shorter period this nearly as regular as the best is the step


def smoothed(values, sigma_frames):
    """Gaussian-weighted local-line smoothing of (n,) or (n, k) values along axis 0.

    Each frame's value is a straight line fitted to its neighbours (Gaussian
    weights, ``sigma_frames`` wide), read at that frame: a steady walk keeps its
    speed up to the first and last frame, where a plain average would drag the
    ends inward. NaN values weigh nothing; frames with too few neighbours
    within reach stay NaN.
    """
    v = np.asarray(values, dtype=np.float64)
    flat = v.reshape(v.shape[0], -1)
    if sigma_frames <= 0 or v.shape[0] == 0:
        return v.copy()
    r = int(np.ceil(3 * sigma_frames))
    u = np.arange(-r, r + 1, dtype=np.float64)
    k = np.exp(-0.5 * (u / sigma_frames) ** 2)
    out = np.empty_like(flat)
    for c in range(flat.shape[1]):
        good = np.isfinite(flat[:, c])
        x = np.where(good, flat[:, c], 0.0)
        g = good.astype(np.float64)

        def near(signal, kernel):   # sum over m of signal[i + m] * kernel[m]
            return np.correlate(np.pad(signal, r), kernel, mode="valid")

        s0, s1, s2 = near(g, k), near(g, k * u), near(g, k * u * u)
        v0, v1 = near(x, k), near(x, k * u)
        det = s0 * s2 - s1 * s1
        with np.errstate(invalid="ignore", divide="ignore"):
            line = (s2 * v0 - s1 * v1) / det
            mean = v0 / s0
        # Too few neighbours for a line (one side only, a single point): their mean.
        out[:, c] = np.where(det > 1e-6 * np.maximum(s0, 1e-12) ** 2, line,
                             np.where(s0 > 1e-6, mean, np.nan))
    return out.reshape(v.shape)


def filled(values):
    """(n, k) values with NaN rows filled: linear between finite rows, held at the ends."""
    out = np.array(values, dtype=np.float64)
    good = np.isfinite(out).all(axis=1)
    if not good.any():
        return out
    idx = np.arange(out.shape[0])
    for c in range(out.shape[1]):
        out[:, c] = np.interp(idx, idx[good], out[good, c])
    return out


def floor_path(camera, track, fps):
    """The person's floor position (n, 2) in metres, every frame of the track.

    The ground contact of each frame is met with the floor through ``camera``
    (:meth:`~.footage_camera.FootageCamera.floor_points`), smoothed over
    :data:`SMOOTH_SECONDS`, and frames where nobody is in view, the bottom of
    the picture cuts the feet off, or the figure is shorter than
    :data:`~.footage_camera.UPRIGHT_SHARE` of a person standing there (legs
    hidden behind furniture, crouching, lying) are filled in between (held
    before the first and after the last sighting). All NaN when
    the person is never seen on the floor.
    """
    points = camera.floor_points(track.contact * camera.size[0])
    points[~on_floor(camera, track)] = np.nan
    return filled(smoothed(points, SMOOTH_SECONDS * fps))


def on_floor(camera, track):
    """Whether each frame's ground contact is where the person's feet are (n,) bool.

    Not where the bottom edge of the picture cuts the feet off, and not where the figure
    is shorter than :data:`~.footage_camera.UPRIGHT_SHARE` of a person standing there
    (legs hidden behind a table, crouching, lying), nor where the contact is at or
    above the horizon or nobody is in view.
    """
    feet_out = track.contact[:, 1] >= track.aspect - 1e-4   # the bottom edge cuts them (JSON rounding)
    with np.errstate(invalid="ignore"):
        tall_enough = _height_shares(camera, track, track.top)[0] >= UPRIGHT_SHARE   # NaN: not
    return ~feet_out & tall_enough


def _height_shares(camera, track, *rows):
    """(shares..., standing) (n,) each: the height of each of ``rows`` (y, picture
    widths, (n,)) above the ground contact over that of a person standing on it, and
    that person's height in pixels (NaN at or above the horizon)."""
    contact = track.contact * camera.size[0]
    standing = contact[:, 1] - camera.standing_tops(contact)
    with np.errstate(invalid="ignore", divide="ignore"):
        return tuple((contact[:, 1] - y * camera.size[0]) / standing for y in rows) + (standing,)


def centre_height(camera, track):
    """How high the figure's centre is (n,), as a share of where it is while they stand.

    The centre (the mean row of the figure's pixels) above the ground contact, over the
    height of a person standing there (:meth:`~.footage_camera.FootageCamera.standing_tops`),
    divided by its median over the frames where the figure is upright (at least
    :data:`~.footage_camera.UPRIGHT_SHARE` of a standing person): about 1 while the person
    stands or walks, falling towards 0.2 as they lie down, and, unlike the figure's top,
    not held up by raised arms. What a one-shot motion is lined up with
    (:mod:`.lineup`). NaN where nobody is in view, the picture's edge cuts the figure,
    the contact is at or above the horizon, or the track has no centre (recorded
    before it was kept); all NaN when the figure is never seen upright.
    """
    share, centre, standing = _height_shares(camera, track, track.top, track.centre)
    centre[~track.whole | ~(standing > 0)] = np.nan
    with np.errstate(invalid="ignore"):
        upright = np.isfinite(centre) & (share >= UPRIGHT_SHARE)
    if not upright.any():
        return np.full(centre.shape, np.nan)
    return centre / float(np.median(centre[upright]))


def velocity(path, fps):
    """Per-frame velocity (n, 2) of a path in metres a second (central differences)."""
    p = np.asarray(path, dtype=np.float64)
    if p.shape[0] < 2:
        return np.zeros_like(p)
    return np.gradient(p, axis=0) * fps


def heading(path, fps):
    """(angle (n,) radians from +x, speed (n,) m/s) of travel along a floor path.

    Read off the path smoothed over :data:`HEADING_SECONDS` more: the ground
    contact hops between the feet at every step, which turns a velocity read
    frame by frame tens of degrees either way.
    """
    v = velocity(smoothed(path, HEADING_SECONDS * fps), fps)
    return np.arctan2(v[:, 1], v[:, 0]), np.linalg.norm(v, axis=1)


def step_rate(spread, fps):
    """Steps a second read off the lower legs' spread (n,), or None when it shows no
    step rhythm (fewer than two step periods, or a weak peak).

    The spread is detrended (its mean over the longest step period removed)
    and the step period is the shortest autocorrelation peak within the
    periods people step at (:data:`STEP_SECONDS`) that is nearly as high as the
    highest (:data:`SUBHARMONIC_SHARE`), refined to a fraction of a frame by a
    parabola through the peak.
    """
    s = np.asarray(spread, dtype=np.float64)
    lo, hi = (int(round(t * fps)) for t in STEP_SECONDS)
    if np.isfinite(s).sum() < 2 * hi or lo < 2:
        return None
    s = filled(s[:, None])[:, 0]
    s = s - np.convolve(s, np.ones(hi) / hi, mode="same")
    s = s[hi // 2: s.size - hi // 2]
    if s.size < 2 * hi or not s.std() > 0:
        return None
    s = (s - s.mean()) / s.std()
    ac = np.array([np.mean(s[:-k] * s[k:]) for k in range(1, hi + 2)])
    lags = np.arange(lo, hi + 1)
    peaks = [k for k in lags if ac[k - 1] >= ac[k - 2] and ac[k - 1] >= ac[k]]
    if not peaks:
        return None
    best = max(ac[j - 1] for j in peaks)
    if best < MIN_PERIODICITY:
        return None
    # The shortest period that repeats nearly as well as the best: a rhythm also repeats
    # at two and three of its periods, and those must not be taken for it.
    k = min(j for j in peaks if ac[j - 1] >= SUBHARMONIC_SHARE * best)
    a, b, c = ac[k - 2], ac[k - 1], ac[k]
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) < 0 else 0.0
    return float(fps / (k + shift))
