"""The footage's camera, recovered from the person in it, and their path on the floor.

An uncalibrated camera is modelled as a level pinhole (no roll) at height
``h`` above a flat floor, pitched down by ``pitch``, with a focal length from
the footage or a default field of view. A person standing upright is a
vertical segment of known height (``person_height``) whose nearest toe is on
the floor: for a camera (pitch, height), each upright frame's ground contact
says where the person stands, and so where the top of their head must show
in the picture, and in which column: a camera tilted down sees verticals
lean away from the picture's middle, the more the farther out they stand,
so the head is not straight over the feet. The camera is the one whose
predicted tops fit the tops seen and whose predicted lean fits the heads
seen over the contacts (the misses measured in the picture, as shares of the
figure's height, so a camera is never preferred for being insensitive to
them; a lean the person keeps through a segment, a runner's, is theirs and
left out). Only the right camera keeps fitting as the person moves nearer
and farther, and across the picture. Where the
person keeps one distance the footage cannot tell (a ridge of cameras fits
equally well), so two priors decide there: the matched ring view's elevation
(15° wide: the ring's elevations are 30° apart) and the heights cameras are
held or hung at (:data:`TYPICAL_HEIGHT`, a factor of 1.4 either way: a phone
at chest height to a camera under a ceiling). The person's floor position in
every frame is then the ground contact's ray met with the floor (ground-plane
back-projection).

The focal length is not fitted here: for a level camera a person cannot
tell it (the top's and the contact's rows keep their ratio at any focal
length, and verticals do not lean), and fitted on the scripted takes of
``bench/keyed`` it did worse than the default field of view
(``docs/benchmarks.md``). It is given: the user's, the file's, or the one
the room's edges pin (:mod:`..footage.room_lens`).

World axes of the result: the camera stands over the origin looking along
+y, z up, metres.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..footage.track import CONTACT_SHARE, HEAD_SHARE
from ..params import FollowParams
from ..render.camera import PinholeCamera, pitched_axes

__all__ = ["FootageCamera", "fit_footage_camera"]

SENSOR_MM = 36.0          # the full-frame sensor a focal length is quoted for
PRIOR_DEG = 15.0          # how far the pitch may be from the matched view's elevation (1 sd)
HEIGHT_NOISE = 0.05       # a silhouette's height wavers this much from frame to frame (1 sd)
TOE_DEPTH = 0.1           # metres the nearest toe stands in front of the point under the head
TYPICAL_HEIGHT = 1.8      # metres: the camera height prior's centre ...
HEIGHT_SPREAD = 0.35      # ... and its width (1 sd of the log height: 1.27-2.55 m)
HEIGHTS = np.exp(np.linspace(np.log(0.3), np.log(30.0), 93))   # camera heights tried (5 % apart)
MAX_FRAMES = 400          # upright frames the fit reads, at most (spread over the clip)
OFF_FLOOR = 20.0          # a frame whose contact the camera would see above the horizon, in noise units
UPRIGHT_SHARE = 0.8       # a figure shorter than this share of a standing person there is not upright
TRIM_ROUNDS = 4           # fits, each without the frames the last one found not upright
LEAN_NOISE = 0.04         # the head's middle wavers this much about the vertical (share of height, 1 sd)
# The head's and the contact's columns are the middles of the figure's top and bottom
# shares (PersonTrack): this share of the figure's height apart, so of its lean.
LEAN_SPAN = 1.0 - (HEAD_SHARE + CONTACT_SHARE) / 2.0


@dataclass(frozen=True)
class FootageCamera:
    """A fitted footage camera.

    Attributes
    ----------
    size : (int, int)
        Footage width and height in pixels.
    focal_px : float
        Focal length in pixels.
    pitch_deg : float
        Downward tilt of the view axis (0 level, positive looking down).
    height : float
        Camera height above the floor (metres).
    person_height : float
        The height of the person the camera was fitted with (metres).
    """

    size: tuple
    focal_px: float
    pitch_deg: float
    height: float
    person_height: float = FollowParams.person_height

    @property
    def lens_mm(self):
        """Focal length on a 36 mm-wide sensor (what Blender's camera takes)."""
        return self.focal_px * SENSOR_MM / self.size[0]

    def pinhole(self):
        """The same camera as a Blender-convention :class:`~..render.camera.PinholeCamera`."""
        m = np.eye(4)
        m[:3, :3] = pitched_axes(np.radians(self.pitch_deg))
        m[2, 3] = self.height
        return PinholeCamera(m, self.lens_mm, SENSOR_MM, SENSOR_MM * self.size[1] / self.size[0],
                             "HORIZONTAL", tuple(int(v) for v in self.size))

    def standing_tops(self, pixels):
        """Rows (n,) where the top of the person standing on each ground-contact pixel (n, 2)
        shows; NaN where the contact is at or above the horizon."""
        return _predicted_tops(np.asarray(pixels, dtype=np.float64), self.size, self.focal_px,
                               np.radians(self.pitch_deg), [self.height], self.person_height)[0]

    def rays(self, pixels):
        """World directions (n, 3) from the camera through pixels (n, 2) (x right, y down)."""
        return _directions(np.asarray(pixels, dtype=np.float64), self.size, self.focal_px,
                           np.radians(self.pitch_deg))

    def floor_points(self, pixels):
        """Pixels (n, 2) → floor points (n, 2) (x, y in metres); NaN at or above the horizon."""
        d = self.rays(pixels)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] < 0, self.height / -d[:, 2], np.nan)
        return d[:, :2] * t[:, None]


def _directions(pixels, size, focal, pitch):
    """World ray directions (n, 3) of pixels (x right, y down) from the camera."""
    w, h = size
    x = (pixels[:, 0] - w / 2.0) / focal
    y = (h / 2.0 - pixels[:, 1]) / focal
    local = np.stack([x, y, -np.ones_like(x)], axis=1)
    return local @ pitched_axes(pitch).T


def _predicted_tops(contact, size, focal, pitch, heights, person_height):
    """Picture rows (m, n) where the top of a ``person_height`` figure standing on each
    frame's contact would show, for camera ``heights`` (m,) at one ``pitch``; NaN where the
    contact is at or above the horizon.

    The contact is the nearest toe, :data:`TOE_DEPTH` nearer the camera than
    the point under the head.
    """
    foot = _directions(contact, size, focal, pitch)
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(foot[:, 2:3] < 0, foot[:, :2] / -foot[:, 2:3], np.nan)   # floor per metre
    toe = reach / np.linalg.norm(reach, axis=1, keepdims=True) * TOE_DEPTH
    h = np.asarray(heights, dtype=np.float64)[:, None, None]
    head = np.concatenate([h * reach[None] + toe[None],
                           np.broadcast_to(person_height - h, h.shape[:1] + (reach.shape[0], 1))],
                          axis=2)                                   # from the camera, world axes
    local = head @ pitched_axes(pitch)                              # camera axes
    with np.errstate(divide="ignore", invalid="ignore"):
        rows = size[1] / 2.0 - focal * local[..., 1] / -local[..., 2]
    return np.where(local[..., 2] < 0, rows, np.nan)


def _vertical_slopes(pixels, size, focal, pitch):
    """Column change per row (n,) of the picture of a vertical line through each pixel
    (n, 2). A level camera sees verticals upright; one pitched down sees them meet at
    the vanishing point straight under the picture's middle, ``focal / tan(pitch)``
    below it, so they lean away from the middle column, the more the farther out.
    It depends on the pitch and the focal length alone, not on the camera's height."""
    t = np.tan(pitch)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (pixels[:, 0] - size[0] / 2.0) * t / ((pixels[:, 1] - size[1] / 2.0) * t - focal)


def fit_footage_camera(track, size, upright, elevation_deg=0.0,
                       person_height=FollowParams.person_height,
                       hfov_deg=FollowParams.unknown_field_of_view, camera_height=None,
                       pitch_deg=None, groups=None):
    """Fit the camera of a clip from its person track.

    Parameters
    ----------
    track : PersonTrack
    size : (int, int)
        Footage width and height in pixels.
    upright : ndarray of bool, shape (track.n_frames,)
        Frames where the person stands or walks upright (their height is ``person_height``).
    elevation_deg : float
        The matched ring view's elevation: the pitch's prior.
    person_height : float
        Metres.
    hfov_deg : float
        Horizontal field of view (default: an unknown camera's).
    camera_height, pitch_deg : float, optional
        Known values, which replace the fitted ones.
    groups : ndarray of int, shape (track.n_frames,), optional
        The segment of each frame: each segment's own lean (a runner leans into
        the run) is left out of the heads' fit, how the lean changes across the
        picture is not. One group when None.

    Returns
    -------
    FootageCamera
    """
    if not 1.0 <= hfov_deg <= 170.0:
        raise InputError(f"the field of view must be within 1-170 degrees, got {hfov_deg}")
    if not person_height > 0 or (camera_height is not None and not camera_height > 0):
        raise InputError("the person's and the camera's heights must be positive metres")
    w = float(size[0])
    focal = w / 2.0 / np.tan(np.radians(hfov_deg) / 2.0)
    use = np.flatnonzero(np.asarray(upright, bool) & track.visible)
    use = use[np.linspace(0, use.size - 1, min(use.size, MAX_FRAMES)).astype(int)] if use.size else use
    seen = _Seen(track.contact[use] * w, track.top[use] * w, track.head_x[use] * w,
                 np.zeros(use.size, int) if groups is None else np.asarray(groups)[use])
    fixed = (pitch_deg, camera_height)
    prior = _prior_pitch(seen.contact, seen.top, size, focal, elevation_deg)
    keep = np.ones(use.size, bool)
    for _ in range(TRIM_ROUNDS):
        pitch, height = _best_camera(seen.take(keep), size, focal, prior, person_height, fixed)
        # Frames where the figure is much shorter than a standing person there would be
        # (crouched, lying, legs hidden) are not upright after all: fit again without them.
        predicted = _predicted_tops(seen.contact, size, focal, np.radians(pitch), [height],
                                    person_height)[0]
        ratio = (seen.contact[:, 1] - seen.top) / np.maximum(seen.contact[:, 1] - predicted, 1e-9)
        upright_now = np.isfinite(predicted) & (ratio >= UPRIGHT_SHARE)
        if upright_now.sum() < 2 or np.array_equal(upright_now, keep):
            break
        keep = upright_now
    return FootageCamera(tuple(int(v) for v in size), float(focal), pitch, height,
                         float(person_height))


@dataclass(frozen=True)
class _Seen:
    """The upright frames a camera is fitted to: contact (n, 2), top (n,) and head
    column (n,; NaN where unknown) in pixels, and each frame's segment (n,)."""

    contact: np.ndarray
    top: np.ndarray
    head: np.ndarray
    group: np.ndarray

    def take(self, which):
        return _Seen(self.contact[which], self.top[which], self.head[which], self.group[which])


def _best_camera(seen, size, focal, prior, person_height, fixed):
    """(pitch, height) of least cost on a grid, then refined around the best;
    ``fixed`` is (pitch, height), each None or known."""
    pitch_deg, camera_height = fixed
    pitches = np.arange(-30.0, 89.5, 1.0) if pitch_deg is None else np.array([float(pitch_deg)])
    heights = HEIGHTS if camera_height is None else np.array([float(camera_height)])
    costs = np.array([_costs(seen, size, focal, p, heights, person_height, prior)
                      for p in pitches])
    if not np.isfinite(costs).any():
        raise InputError("nobody is seen standing with their feet on the floor, so the "
                         "camera's height cannot be found: give it (camera height)")
    i, j = np.unravel_index(int(np.nanargmin(costs)), costs.shape)
    pitch, height = float(pitches[i]), float(heights[j])
    if pitch_deg is None or camera_height is None:
        fine_p = np.arange(pitch - 1.0, pitch + 1.0, 0.1) if pitch_deg is None else pitches
        fine_h = height * np.exp(np.linspace(-0.05, 0.05, 21)) if camera_height is None else heights
        fine = np.array([_costs(seen, size, focal, p, fine_h, person_height, prior)
                         for p in fine_p])
        i, j = np.unravel_index(int(np.nanargmin(fine)), fine.shape)
        pitch, height = float(fine_p[i]), float(fine_h[j])
    return pitch, height


def _prior_pitch(contact, top, size, focal, elevation_deg):
    """The pitch the matched ring view suggests: its elevation is that of the ray to the
    figure's middle, so the view axis is that much above or below it."""
    if not contact.size:
        return elevation_deg
    centre = (contact[:, 1] + top) / 2.0
    return elevation_deg - float(np.degrees(np.median(np.arctan((centre - size[1] / 2.0) / focal))))


def _costs(seen, size, focal, pitch, heights, person_height, prior):
    """Cost (m,) of each camera height at one pitch (MAP): each frame's top as predicted
    against as seen, in shares of the figure's height over the height noise (a Cauchy
    loss, so a few frames with a leg behind a chair do not decide); the lean of the
    line from the contact to the head likewise, over :data:`LEAN_NOISE`
    (:func:`_lean_misses`); plus both priors (the pitch near the matched view's, the
    height near a typical camera's)."""
    predicted = _predicted_tops(seen.contact, size, focal, np.radians(pitch), heights,
                                person_height)
    if not np.isfinite(predicted).any():
        return np.full(heights.shape, np.nan)
    tall = np.maximum(seen.contact[:, 1] - seen.top, 1.0)
    miss = (predicted - seen.top[None]) / tall[None] / HEIGHT_NOISE
    data = np.where(np.isfinite(miss), np.log1p(miss ** 2), np.log1p(OFF_FLOOR ** 2)).sum(axis=1)
    lean = _lean_misses(seen, tall, size, focal, np.radians(pitch))
    typical = ((np.log(heights) - np.log(TYPICAL_HEIGHT)) / HEIGHT_SPREAD) ** 2
    return data + np.log1p(lean ** 2).sum() + ((pitch - prior) / PRIOR_DEG) ** 2 + typical


def _lean_misses(seen, tall, size, focal, pitch):
    """Per frame (n,), in :data:`LEAN_NOISE` units of the figure's height: how far the
    head's column is from the picture's vertical through the contact's, less its
    segment's median (a lean the person keeps through a segment, a runner's, is
    theirs, not the camera's); 0 where a frame has no head column, or its segment
    fewer than two frames with one.

    The contact's and the head's columns are the middles of the figure's bottom and
    top shares (:class:`~..footage.track.PersonTrack`): the vertical is taken through
    the contact's column at the middle of the bottom share, and compared over the
    :data:`LEAN_SPAN` of the height between the two middles.
    """
    low = seen.contact[:, 1] - CONTACT_SHARE / 2.0 * tall
    slope = _vertical_slopes(np.stack([seen.contact[:, 0], low], axis=1), size, focal, pitch)
    misses = ((seen.head - seen.contact[:, 0]) / tall + LEAN_SPAN * slope) / LEAN_NOISE
    out = np.zeros(misses.shape)
    known = np.isfinite(misses)
    for g in np.unique(seen.group[known]):
        frames = np.flatnonzero(known & (seen.group == g))
        if frames.size >= 2:
            out[frames] = misses[frames] - np.median(misses[frames])
    return out
