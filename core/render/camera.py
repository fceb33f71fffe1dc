"""Pinhole cameras as Blender defines them, and the patent's camera ring.

:class:`PinholeCamera` projects world points to pixels exactly like a Blender
camera object (perspective, lens in mm, sensor width/height and fit, shift,
resolution), so silhouettes rasterised here line up with Blender renders.
:func:`ring_poses` places cameras at equal angles and an equal distance
around the subject, horizontally and above/below it (patent, Fig. 2).
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["PinholeCamera", "RingView", "ring_poses", "fit_distance", "look_at", "project_many"]


@dataclass(frozen=True)
class PinholeCamera:
    """A perspective camera.

    Attributes
    ----------
    matrix_world : ndarray of float64, shape (4, 4)
        Camera-to-world transform; the camera looks along its local −z with +y up.
    lens : float
        Focal length in mm.
    sensor_width, sensor_height : float
        Sensor size in mm.
    sensor_fit : {"AUTO", "HORIZONTAL", "VERTICAL"}
    resolution : (int, int)
        Image (width, height) in pixels.
    shift : (float, float)
        Lens shift as a fraction of the image side along the sensor fit.
    """

    matrix_world: np.ndarray
    lens: float
    sensor_width: float
    sensor_height: float
    sensor_fit: str
    resolution: tuple
    shift: tuple = (0.0, 0.0)

    def _fit(self):
        """(sensor size in mm, image size in pixels) along the fitted direction."""
        w, h = self.resolution
        if self.sensor_fit == "AUTO":
            return self.sensor_width, max(w, h)
        if self.sensor_fit == "HORIZONTAL":
            return self.sensor_width, w
        return self.sensor_height, h

    def pixels_per_unit(self):
        """Pixels per unit of x/z (and y/z) on the image plane."""
        sensor, pixels = self._fit()
        return self.lens / sensor * pixels

    def intrinsics(self):
        """(pixels per unit, centre x, centre y) of the image plane, shift included."""
        w, h = self.resolution
        side = self._fit()[1]
        # Shifting the lens moves the frame, so the picture moves the other way.
        return self.pixels_per_unit(), w / 2.0 - self.shift[0] * side, h / 2.0 + self.shift[1] * side

    def project(self, points):
        """World points (n, 3) → pixel coordinates (n, 2) (x right, y down) and depth (n,).

        Depth is the distance in front of the camera along its view axis;
        points at or behind the camera get NaN pixel coordinates.
        """
        p = np.asarray(points, dtype=np.float64)
        inv = np.linalg.inv(np.asarray(self.matrix_world, dtype=np.float64))
        cam = p @ inv[:3, :3].T + inv[:3, 3]
        depth = -cam[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = cam[:, 0] / depth
            v = cam[:, 1] / depth
        k, cx, cy = self.intrinsics()
        x = cx + u * k
        y = cy - v * k
        xy = np.stack([x, y], axis=1)
        xy[depth <= 0] = np.nan
        return xy, depth


def project_many(cameras, points):
    """Pixel positions (n_cameras, n, 2) of world points in every camera (NaN behind one)."""
    p = np.asarray(points, dtype=np.float64)
    inv = np.linalg.inv(np.stack([np.asarray(c.matrix_world, dtype=np.float64) for c in cameras]))
    cam = np.matmul(p[None], inv[:, :3, :3].transpose(0, 2, 1)) + inv[:, None, :3, 3]
    intr = np.array([c.intrinsics() for c in cameras])
    depth = -cam[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        x = intr[:, None, 1] + cam[..., 0] / depth * intr[:, None, 0]
        y = intr[:, None, 2] - cam[..., 1] / depth * intr[:, None, 0]
    xy = np.stack([x, y], axis=-1)
    xy[depth <= 0] = np.nan
    return xy


@dataclass(frozen=True)
class RingView:
    """Where one ring camera stands, in degrees (azimuth 0 = in front of the avatar)."""

    azimuth_deg: float
    elevation_deg: float
    matrix_world: np.ndarray


def look_at(eye, target, up=(0.0, 0.0, 1.0)):
    """Camera-to-world matrix (4, 4) of a camera at ``eye`` looking at ``target``."""
    eye, target = np.asarray(eye, np.float64), np.asarray(target, np.float64)
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    if np.linalg.norm(right) < 1e-9:  # looking straight up or down
        right = np.array([1.0, 0.0, 0.0])
    right /= np.linalg.norm(right)
    cam_up = np.cross(back, right)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, cam_up, back, eye
    return m


def pitched_axes(pitch):
    """Camera-to-world rotation of a level camera looking along +y, pitched down by
    ``pitch`` (radians): (3, 3), or (k, 3, 3) for ``pitch`` of shape (k,).

    The one home of the footage camera's convention (world x right, y forward, z up;
    camera x right, y up, z backwards, as Blender's cameras): its columns are the
    camera's axes in world coordinates, so ``world = axes @ local`` and
    ``local = world @ axes`` for row vectors.
    """
    pitch = np.asarray(pitch, dtype=np.float64)
    c, s = np.cos(pitch), np.sin(pitch)
    zero, one = np.zeros_like(c), np.ones_like(c)
    # Columns: right (1, 0, 0), up (0, s, c), backwards (0, -c, s).
    return np.stack([np.stack([one, zero, zero], -1), np.stack([zero, s, -c], -1),
                     np.stack([zero, c, s], -1)], -2)


def ring_poses(target, distance, n_azimuths=12, elevations=(0.0, 30.0)):
    """Camera poses at equal angles and distance around ``target``.

    Parameters
    ----------
    target : array-like, shape (3,)
        Point every camera looks at.
    distance : float
        Metres from ``target``.
    n_azimuths : int
        Cameras per elevation, 360° / n apart, the first in front (−y).
    elevations : sequence of float
        Degrees above (positive, looking down) or below (negative) the horizon.

    Returns
    -------
    list of RingView
    """
    if isinstance(n_azimuths, bool) or not isinstance(n_azimuths, (int, np.integer)) or n_azimuths < 1:
        raise InputError(f"the camera ring needs at least one azimuth, got {n_azimuths!r}")
    elevations = [float(e) for e in elevations]
    if not elevations:
        raise InputError("the camera ring needs at least one elevation")
    if any(not -89.0 <= e <= 89.0 for e in elevations):
        raise InputError(f"elevations must be within ±89°, got {elevations}")
    if not float(distance) > 0:
        raise InputError(f"ring distance must be positive, got {distance}")
    target = np.asarray(target, dtype=np.float64)
    views = []
    for el in elevations:
        for i in range(int(n_azimuths)):
            az = 360.0 * i / n_azimuths
            a, e = np.radians(az), np.radians(el)
            eye = target + distance * np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e),
                                                np.sin(e)])
            views.append(RingView(az, el, look_at(eye, target)))
    return views


def fit_distance(points, lens, sensor, margin=1.15):
    """Distance at which a sphere around ``points`` fills the shorter image side.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Everything the cameras must see (e.g. the avatar over a whole motion).
    lens, sensor : float
        Focal length and the sensor size along the image's shorter side (mm).
    margin : float
        Extra room around the sphere.

    Returns
    -------
    (centre ndarray (3,), distance float)
    """
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] == 0 or not np.isfinite(p).all():
        raise InputError("fit_distance needs finite points of shape (n, 3)")
    centre = (p.min(axis=0) + p.max(axis=0)) / 2.0
    radius = float(np.linalg.norm(p - centre, axis=1).max()) * margin
    half_fov = np.arctan(sensor / (2.0 * lens))
    return centre, max(radius / np.sin(half_fov), radius * 1.01)
