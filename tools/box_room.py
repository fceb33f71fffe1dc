"""A picture of a box room through a known camera: the room the scripted takes are filmed in.

A developer helper (tests, ``bench/keyed``): every pixel's ray from a
:class:`~eigenmotion.core.transfer.footage_camera.FootageCamera` (over the
origin, looking along +y, z up) is followed to the face of a box room it
leaves by: a tiled floor, walls of three greys with a door, a window and a
skirting board, a ceiling. The room is turned by ``turn`` degrees about the
vertical, so its edges meet at vanishing points off the picture's axes, as a
room filmed from a corner does. Exact by construction: the edges are where
the room's own geometry puts them.
"""

import numpy as np

from eigenmotion.core.rotations import yaw_rotation

__all__ = ["box_room"]

TILE = 0.5   # metres


def box_room(camera, turn=25.0, extent=(-4.0, 4.0, -1.5, 9.0, 0.0, 3.3), seed=0):
    """(h, w, 3) uint8 picture of the room through ``camera`` (the camera must stand inside)."""
    w, h = camera.size
    xs, ys = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    rays = camera.rays(np.stack([xs.ravel(), ys.ravel()], axis=1))
    d = (rays @ yaw_rotation(-np.radians(turn)).T).reshape(h, w, 3)     # in the room's axes
    origin = np.array([0.0, 0.0, camera.height])
    lo, hi = np.array(extent[0::2]), np.array(extent[1::2])
    with np.errstate(divide="ignore", invalid="ignore"):
        exits = np.where(d > 0, (hi - origin) / d, (lo - origin) / d)
    exits = np.where(np.isfinite(exits) & (exits > 0), exits, np.inf)
    axis = np.argmin(exits, axis=-1)
    point = origin + d * np.min(exits, axis=-1)[..., None]
    positive = np.take_along_axis(d, axis[..., None], -1)[..., 0] > 0
    grey = _face_colours(axis, positive, point)
    rng = np.random.default_rng(seed)
    tint = np.array([1.0, 0.97, 0.92]) * rng.uniform(0.9, 1.1)
    return np.clip(grey[..., None] * tint, 0, 255).astype(np.uint8)


def _face_colours(axis, positive, point):
    """Grey level of each pixel from the face it sees and where on it."""
    x, y, z = point[..., 0], point[..., 1], point[..., 2]
    grey = np.full(axis.shape, 200.0)                                    # ceiling
    floor = (axis == 2) & ~positive
    tiles = (np.floor(x / TILE) + np.floor(y / TILE)) % 2
    grey[floor] = np.where(tiles[floor] > 0, 95.0, 140.0)
    walls = axis < 2
    shade = np.where(axis == 0, np.where(positive, 150.0, 175.0), np.where(positive, 125.0, 185.0))
    grey[walls] = shade[walls]
    grey[walls & (z < 0.12)] = 70.0                                      # skirting board
    along = np.where(axis == 0, y, x)
    door = walls & (axis == 1) & positive & (np.abs(along - 1.0) < 0.45) & (z < 2.05)
    window = walls & (axis == 0) & positive & (np.abs(along - 4.0) < 0.7) & (np.abs(z - 1.6) < 0.55)
    grey[door] = 80.0
    grey[window] = 235.0
    return grey
