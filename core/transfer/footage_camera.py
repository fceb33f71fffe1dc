"""The footage's camera, recovered from the person in it, and their path on the floor.

An uncalibrated camera is modelled as a level pinhole (no roll) at height
``h`` above a flat floor, pitched down by ``pitch``, with a focal length from
the footage or a default field of view. A person standing upright is a
vertical segment of known height (``person_height``) whose nearest toe is on
the floor: for a camera (pitch, height), each upright frame's ground contact
says where the person stands, and so where the top of their head must show
in the picture. The camera is the one whose predicted tops fit the tops seen
(the misses measured in the picture, as shares of the figure's height, so a
camera is never preferred for being insensitive to them). Only the right
camera keeps fitting as the person moves nearer and farther. Where the
person keeps one distance the footage cannot tell (a ridge of cameras fits
equally well), so two priors decide there: the matched ring view's elevation
(15° wide: the ring's elevations are 30° apart) and the heights cameras are
held or hung at (:data:`TYPICAL_HEIGHT`, a factor of 1.4 either way: a phone
at chest height to a camera under a ceiling). The person's floor position in
every frame is then the ground contact's ray met with the floor (ground-plane
back-projection).

World axes of the result: the camera stands over the origin looking along
+y, z up, metres.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..params import FollowParams
from ..render.camera import PinholeCamera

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
        m[:3, :3] = _camera_axes(np.radians(self.pitch_deg))
        m[2, 3] = self.height
        return PinholeCamera(m, self.lens_mm, SENSOR_MM, SENSOR_MM * self.size[1] / self.size[0],
                             "HORIZONTAL", tuple(int(v) for v in self.size))

    def standing_tops(self, pixels):
        """Rows (n,) where the top of the person standing on each ground-contact pixel (n, 2)
        shows; NaN where the contact is at or above the horizon."""
        return _predicted_tops(np.asarray(pixels, dtype=np.float64), self.size, self.focal_px,
                               np.radians(self.pitch_deg), [self.height], self.person_height)[0]

    def floor_points(self, pixels):
        """Pixels (n, 2) → floor points (n, 2) (x, y in metres); NaN at or above the horizon."""
        d = _directions(np.asarray(pixels, dtype=np.float64), self.size, self.focal_px,
                        np.radians(self.pitch_deg))
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[:, 2] < 0, self.height / -d[:, 2], np.nan)
        return d[:, :2] * t[:, None]


def _camera_axes(pitch):
    """Camera-to-world rotation (3, 3): local -z looks along +y tilted down by ``pitch``."""
    c, s = np.cos(pitch), np.sin(pitch)
    forward, up = np.array([0.0, c, -s]), np.array([0.0, s, c])
    return np.stack([np.array([1.0, 0.0, 0.0]), up, -forward], axis=1)


def _directions(pixels, size, focal, pitch):
    """World ray directions (n, 3) of pixels (x right, y down) from the camera."""
    w, h = size
    x = (pixels[:, 0] - w / 2.0) / focal
    y = (h / 2.0 - pixels[:, 1]) / focal
    local = np.stack([x, y, -np.ones_like(x)], axis=1)
    return local @ _camera_axes(pitch).T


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
    local = head @ _camera_axes(pitch)                              # camera axes
    with np.errstate(divide="ignore", invalid="ignore"):
        rows = size[1] / 2.0 - focal * local[..., 1] / -local[..., 2]
    return np.where(local[..., 2] < 0, rows, np.nan)


def fit_footage_camera(track, size, upright, elevation_deg=0.0,
                       person_height=FollowParams.person_height,
                       hfov_deg=FollowParams.unknown_field_of_view, camera_height=None,
                       pitch_deg=None):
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
    contact, top = track.contact[use] * w, track.top[use] * w
    prior = _prior_pitch(contact, top, size, focal, elevation_deg)
    keep = np.ones(contact.shape[0], bool)
    for _ in range(TRIM_ROUNDS):
        pitch, height = _best_camera(contact[keep], top[keep], size, focal, prior, person_height,
                                     pitch_deg, camera_height)
        # Frames where the figure is much shorter than a standing person there would be
        # (crouched, lying, legs hidden) are not upright after all: fit again without them.
        predicted = _predicted_tops(contact, size, focal, np.radians(pitch), [height],
                                    person_height)[0]
        ratio = (contact[:, 1] - top) / np.maximum(contact[:, 1] - predicted, 1e-9)
        upright_now = np.isfinite(predicted) & (ratio >= UPRIGHT_SHARE)
        if upright_now.sum() < 2 or np.array_equal(upright_now, keep):
            break
        keep = upright_now
    return FootageCamera(tuple(int(v) for v in size), float(focal), pitch, height,
                         float(person_height))


def _best_camera(contact, top, size, focal, prior, person_height, pitch_deg, camera_height):
    """(pitch, height) of least cost on a grid, then refined around the best."""
    pitches = np.arange(-30.0, 89.5, 1.0) if pitch_deg is None else np.array([float(pitch_deg)])
    heights = HEIGHTS if camera_height is None else np.array([float(camera_height)])
    costs = np.array([_costs(contact, top, size, focal, p, heights, person_height, prior)
                      for p in pitches])
    if not np.isfinite(costs).any():
        raise InputError("nobody is seen standing with their feet on the floor, so the "
                         "camera's height cannot be found: give it (camera height)")
    i, j = np.unravel_index(int(np.nanargmin(costs)), costs.shape)
    pitch, height = float(pitches[i]), float(heights[j])
    if pitch_deg is None or camera_height is None:
        fine_p = np.arange(pitch - 1.0, pitch + 1.0, 0.1) if pitch_deg is None else pitches
        fine_h = height * np.exp(np.linspace(-0.05, 0.05, 21)) if camera_height is None else heights
        fine = np.array([_costs(contact, top, size, focal, p, fine_h, person_height, prior)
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


def _costs(contact, top, size, focal, pitch, heights, person_height, prior):
    """Cost (m,) of each camera height at one pitch (MAP): each frame's top as predicted
    against as seen, in shares of the figure's height over the height noise (a Cauchy
    loss, so a few frames with a leg behind a chair do not decide), plus both priors
    (the pitch near the matched view's, the height near a typical camera's)."""
    predicted = _predicted_tops(contact, size, focal, np.radians(pitch), heights, person_height)
    seen = np.maximum(contact[:, 1] - top, 1.0)
    miss = (predicted - top[None]) / seen[None] / HEIGHT_NOISE
    data = np.where(np.isfinite(miss), np.log1p(miss ** 2), np.log1p(OFF_FLOOR ** 2)).sum(axis=1)
    if not np.isfinite(predicted).any():
        return np.full(heights.shape, np.nan)
    typical = ((np.log(heights) - np.log(TYPICAL_HEIGHT)) / HEIGHT_SPREAD) ** 2
    return data + ((pitch - prior) / PRIOR_DEG) ** 2 + typical
