"""The footage's focal length, read from the straight edges of the room it films.

A person alone cannot tell a camera's focal length: the top's and the
contact's rows keep their ratio at any focal length, and the lean of
verticals gives only ``focal / tan(pitch)`` (``core/transfer/footage_camera.py``).
A room can. Its walls, floor, doors and furniture are mostly built along
three perpendicular directions (one vertical, two horizontal), so their edges
in the picture meet at three vanishing points, and the vanishing points of
perpendicular directions pin the focal length: for a level pinhole camera
(no roll, principal point at the middle) the three points follow from the
focal length, the pitch and the room's turn about the vertical, and only the
right three put every edge on a line through one of them.

The fit is a search over those three parameters for the most edge length
that points at a vanishing point (within :data:`LINE_NOISE` of the picture's
diagonal, the precision of a detected edge). Whether the room pins the
focal length is then measured, not assumed: the whole search is repeated
on random halves of the edges, and the focal length is used only when
their best ones agree within :data:`MAX_SPREAD` (10th to 90th percentile)
and the best is not at an end of the range searched. A room without
perpendicular edges (a field, a curtain), one whose edges fit two lenses,
or one filmed so that every focal length fits it (a level camera facing a
wall squarely) gives None, and keying falls back to the default field of
view.
"""

from dataclasses import dataclass

import cv2
import numpy as np

from ..errors import InputError
from ..render.camera import pitched_axes
from .background import median_plate
from .video import open_footage, sample_frames

__all__ = ["RoomLens", "room_lens", "room_plate", "edges_of"]

LINE_NOISE = 0.0015       # an edge's end is this far off its true line (share of the diagonal, 1 sd)
MIN_EDGE = 0.04           # edges shorter than this share of the diagonal are left out
MAX_EDGES = 300           # the longest edges kept
# The grid searched: log tan of the half field of view (25-130°), the pitch and the room's
# turn (the room is the same turned by 90°); then a finer one about its best.
FIELDS = np.linspace(np.log(np.tan(np.radians(12.5))), np.log(np.tan(np.radians(65.0))), 57)
FINE_FIELD = (FIELDS[1] - FIELDS[0]) / 4.0
PITCHES = np.radians(np.arange(-30.0, 75.01, 3.0))
TURNS = np.radians(np.arange(0.0, 90.0, 3.0))
RESAMPLES = 20            # random halves of the edges the search is repeated on
MAX_SPREAD = 1.15         # halves of the edges agree on the focal length within this factor (10-90 %)
PLATE_FRAMES = 15         # frames whose median is the room


@dataclass(frozen=True)
class RoomLens:
    """The lens a room's edges give.

    Attributes
    ----------
    hfov_deg : float
        Horizontal field of view, degrees.
    pitch_deg : float
        The camera's downward tilt the edges give (degrees).
    spread : float
        Ratio of the 90th to the 10th percentile of the halves' focal lengths.
    edges : int
        Edges measured.
    """

    hfov_deg: float
    pitch_deg: float
    spread: float
    edges: int


def room_plate(path, start=0, end=None, n=PLATE_FRAMES):
    """The median (h, w, 3) uint8 of ``n`` frames spread over ``start..end`` of footage at its
    own resolution (the room with a moving person taken out), or None when none reads."""
    if end is None:
        end = open_footage(path).frame_count - 1
    frames = sample_frames(path, start, end, n)
    return median_plate(frames) if frames else None


def edges_of(image):
    """Straight edges (n, 4) float64 (x1, y1, x2, y2 in pixels) of a picture, longest first."""
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    found = cv2.createLineSegmentDetector().detect(grey)[0]
    if found is None:
        return np.zeros((0, 4))
    seg = found[:, 0].astype(np.float64)
    length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
    keep = np.argsort(-length)[:MAX_EDGES]
    keep = keep[length[keep] >= MIN_EDGE * np.hypot(*grey.shape[:2])]
    return seg[keep]


def room_lens(image, seed=0):
    """Fit the focal length to a room's edges; None where they do not pin it.

    Parameters
    ----------
    image : ndarray, shape (h, w) or (h, w, 3), uint8
        The room (a plate: :func:`room_plate`).
    seed : int
        Of the random halves.

    Returns
    -------
    RoomLens or None
    """
    image = np.asarray(image)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
        raise InputError(f"the room must be an (h, w) or (h, w, 3) uint8 picture, got shape "
                         f"{image.shape} {image.dtype}")
    h, w = image.shape[:2]
    seg = edges_of(image)
    if seg.shape[0] < 8:
        return None
    # On the edges and on random halves of them, over the whole grid: how well the
    # edges pin the focal length is how much the halves' best ones differ (a room
    # whose edges fit two lenses equally well has halves that pick either).
    rng = np.random.default_rng(seed)
    n = seg.shape[0]
    halves = np.argsort(rng.random((RESAMPLES, n)), axis=1) < n // 2
    weights = np.vstack([np.ones(n), halves]).astype(np.float64)
    fields, pitches, turns = _best_on_grid(seg, (w, h), FIELDS, PITCHES, TURNS, weights)
    spread = float(np.exp(np.percentile(fields[1:], 90) - np.percentile(fields[1:], 10)))
    # Edges that fit a lens at an end of the range best do not pin one (a room seen so
    # that every focal length fits it drifts to the longest: its vanishing points
    # move farthest for a small turn).
    at_end = min(abs(fields[0] - FIELDS[0]), abs(fields[0] - FIELDS[-1])) < 1.5 * (FIELDS[1] - FIELDS[0])
    if spread > MAX_SPREAD or at_end:
        return None
    field, pitch = _refined(seg, (w, h), (fields[0], pitches[0], turns[0]))
    return RoomLens(float(np.degrees(2 * np.arctan(np.exp(field)))), float(np.degrees(pitch)),
                    spread, int(n))


def _refined(seg, size, start, rounds=12, shrinks=3):
    """(log tan half-field, pitch) of the best camera near ``start`` (a coarse grid's
    best): a finer grid about it, moved to its best until that is inside the grid (a
    ridge between the focal length and the pitch can lead away from the coarse point),
    then halved, ``shrinks`` times."""
    point = np.array(start, dtype=np.float64)
    span = np.array([2 * FINE_FIELD, np.radians(1.5), np.radians(3.0)])
    steps = np.linspace(-1.0, 1.0, 9)
    for _ in range(rounds):
        best = np.array([v[0] for v in _best_on_grid(
            seg, size, *(point[:, None] + span[:, None] * steps), np.ones((1, seg.shape[0])))])
        inside = np.all(np.abs(best - point) < span - 1e-12)
        point = best
        if inside:
            if shrinks == 0:
                break
            span, shrinks = span / 2.0, shrinks - 1
    return point[0], point[1]


def _best_on_grid(seg, size, fields, pitches, turns, weights, chunk=4096):
    """For each row of ``weights`` (m, n), the (log tan half-field, pitch, turn) whose
    vanishing points the weighted edges support most: three (m,) arrays."""
    w, h = size
    grid = np.stack(np.meshgrid(fields, pitches, turns, indexing="ij"), -1).reshape(-1, 3)
    focal = w / 2.0 / np.exp(grid[:, 0])
    best = np.full(weights.shape[0], -np.inf)
    at = np.zeros(weights.shape[0], int)
    edges = _EdgeTerms(seg, LINE_NOISE * np.hypot(w, h))
    for lo in range(0, grid.shape[0], chunk):
        part = slice(lo, lo + chunk)
        vps = _vanishing_points(focal[part], grid[part, 1], grid[part, 2], size)   # (k, 3, 3)
        score = edges.support(vps) @ weights.T                                   # (k, m)
        k = np.argmax(score, axis=0)
        top = score[k, np.arange(weights.shape[0])]
        better = top > best
        best[better], at[better] = top[better], lo + k[better]
    return grid[at, 0], grid[at, 1], grid[at, 2]


class _EdgeTerms:
    """What an edge's fit to a vanishing point needs, worked out once per edge.

    The distance of the edge's end ``e`` from the line through its middle ``m``
    and a vanishing point ``v`` (homogeneous) is ``|v . (e x m)| / |(m x v)_xy|``,
    and both are linear in ``v`` or its products, so every hypothesis is one
    matrix product against the edges.
    """

    def __init__(self, seg, noise):
        mid = np.stack([(seg[:, 0] + seg[:, 2]) / 2, (seg[:, 1] + seg[:, 3]) / 2], 1)
        end = np.stack([seg[:, 0], seg[:, 1], np.ones(len(seg))], 1)
        self.normal = np.cross(end, np.hstack([mid, np.ones((len(seg), 1))])).T      # (3, n)
        self.spread = np.vstack([np.ones(len(seg)), np.ones(len(seg)), (mid ** 2).sum(1),
                                 -2 * mid[:, 0], -2 * mid[:, 1]])                    # (5, n)
        self.length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
        self.noise = noise

    def support(self, vps):
        """(k, n): each edge's length where it points at one of a hypothesis's three
        vanishing points (k, 3, 3), tapered by how far its end is off that line."""
        x, y, z = vps[..., 0], vps[..., 1], vps[..., 2]
        num = np.abs(vps @ self.normal)                                        # (k, 3, n)
        terms = np.stack([x * x, y * y, z * z, x * z, y * z], -1)              # (k, 3, 5)
        den = np.sqrt(np.maximum(terms @ self.spread, 1e-12))
        off = num / den
        near = np.clip(1.0 - (off / (2.0 * self.noise)) ** 2, 0.0, None)
        return near.max(axis=1) * self.length[None]


def _vanishing_points(focal, pitch, turn, size):
    """Homogeneous picture points (k, 3, 3) of the vertical and the two horizontal room
    directions of each hypothesis (focal, pitch, turn: (k,) each), for a level camera
    pitched down by ``pitch`` (radians) whose room is turned by ``turn`` about the vertical."""
    w, h = size
    ct, st = np.cos(turn), np.sin(turn)
    zero = np.zeros_like(turn)
    # Room directions in world axes (x right, y forward, z up), one row each.
    world = np.stack([np.stack([zero, zero, zero + 1.0], -1), np.stack([ct, st, zero], -1),
                      np.stack([-st, ct, zero], -1)], 1)                       # (k, 3, 3)
    local = world @ pitched_axes(pitch)        # camera axes: x right, y up, z backwards
    cam_x, cam_y, back = local[..., 0], local[..., 1], local[..., 2]
    f = focal[:, None]
    return np.stack([w / 2.0 * -back + f * cam_x, h / 2.0 * -back - f * cam_y, -back], -1)
