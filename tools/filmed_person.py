"""A person-shaped solid filmed through a known camera: the oracle of the camera fit.

The track (:class:`~eigenmotion.core.footage.track.PersonTrack`) of a solid standing at
known floor points, rasterised as capture works, for tests of the footage camera, the
floor path and the keyed performance: the fit must give the camera back, the
back-projection the path.
"""

import cv2
import numpy as np

from eigenmotion.core.footage.track import TrackRecorder
from eigenmotion.core.transfer.footage_camera import FootageCamera

__all__ = ["FILMED_SIZE", "DEPTH", "film_camera", "near_points", "filmed", "across_and_away"]

FILMED_SIZE = (640, 480)
DEPTH = 0.12   # the body's radius: the near toes touch the floor this far in front
ROUND = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)


def film_camera(pitch=20.0, height=2.4, hfov=60.0):
    """A :data:`FILMED_SIZE` footage camera (pitch degrees down, height metres, field of view)."""
    return FootageCamera(FILMED_SIZE, FILMED_SIZE[0] / 2 / np.tan(np.radians(hfov / 2)), pitch,
                         height)


def near_points(path):
    """The floor points nearest the camera (at the origin) of a body standing on ``path``."""
    return path - DEPTH * path / np.linalg.norm(path, axis=1, keepdims=True)


def filmed(camera, path, width=160, person=1.75):
    """The track of a person-shaped solid at each floor point (n, 2) of ``path``,
    rasterised at ``width`` pixels as capture works: a round body of :data:`DEPTH`
    radius up to the shoulders (0.85 of the height) under a round head (0.18 m across,
    from 0.9 of the height to the top), right above the feet, so its nearest point is
    the one straight towards the camera, as a body's nearest toe is."""
    pin = camera.pinhole()
    rec = TrackRecorder()
    scale = width / camera.size[0]
    for i, (x, y) in enumerate(path):
        solid = np.array([[x + r * np.cos(a), y + r * np.sin(a), z] for a in ROUND
                          for r, z in ((DEPTH, 0.0), (DEPTH, 0.85 * person), (0.09, 0.9 * person),
                                       (0.09, person))])
        xy, _ = pin.project(solid)
        mask = np.zeros((int(round(camera.size[1] * scale)), width), np.uint8)
        cv2.fillConvexPoly(mask, cv2.convexHull(np.round(xy * scale).astype(np.int32)), 255)
        rec.push(i, mask)
    return rec.track()


def across_and_away(n=100):
    """Floor points (n, 2) of a walk across the view and away from the camera."""
    t = np.linspace(0.0, 1.0, n)
    return np.stack([-1.5 + 3.0 * t, 3.0 + 4.0 * t], axis=1)
