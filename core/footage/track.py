"""Where the person is in each frame: the silhouette's ground contact, top, head, centre
and stride.

Keying follows the performer (issue 16) through these few numbers per frame,
read off the silhouettes capture finds anyway: the ground contact (the lowest
row of the figure, and the middle of what touches it) is where a camera model
puts the person on the floor; the top and the contact give the figure's
height, from which the camera's scale follows; the middle of the head (the top
tenth of the figure) over the contact says which way the picture's verticals
lean, from which the camera's tilt follows; the height of the figure's centre (the
mean row of its pixels) goes down as the body's mass does, whatever the arms do,
which is when a fall or a sit-down happens; the spread of the lowest
quarter of the figure opens and closes with every step, which gives the
cadence. Coordinates are in units of the picture's width (x right, y down),
whatever the working resolution was, so they hold for the footage itself.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["PersonTrack", "TrackRecorder"]

CONTACT_SHARE = 0.1   # the bottom tenth of the figure is what touches the floor
STRIDE_SHARE = 0.25   # the bottom quarter of a standing figure is its lower legs
HEAD_SHARE = 0.1      # the top tenth of a standing figure is its head


@dataclass(frozen=True)
class PersonTrack:
    """Per-frame silhouette geometry of one clip.

    Attributes
    ----------
    first : int
        Footage frame of row 0.
    aspect : float
        Picture height over width.
    contact : ndarray of float64, shape (n, 2)
        Ground contact (x, y), in picture widths; NaN where nobody is in view.
    top : ndarray of float64, shape (n,)
        Top of the figure (y, picture widths); NaN where nobody is in view.
    spread : ndarray of float64, shape (n,)
        Width of the figure's lowest quarter (picture widths); NaN where nobody is.
    width : ndarray of float64, shape (n,)
        Width of the whole figure (picture widths); NaN where nobody is.
    cut : ndarray of bool, shape (n,)
        The figure touches the picture's edge: its feet, head or a side may be out
        of view, so its contact and height are not the person's.
    head_x : ndarray of float64, shape (n,), optional
        Middle of the figure's top tenth (x, picture widths); NaN where nobody is in
        view, and everywhere for a track recorded before it was kept.
    centre : ndarray of float64, shape (n,), optional
        The figure's centre row (y, picture widths: the mean row of its pixels); NaN
        where nobody is in view, and everywhere for a track recorded before it was kept.
    """

    first: int
    aspect: float
    contact: np.ndarray
    top: np.ndarray
    spread: np.ndarray
    width: np.ndarray
    cut: np.ndarray
    head_x: np.ndarray = None
    centre: np.ndarray = None

    def __post_init__(self):
        for name in ("head_x", "centre"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(self.top.shape, np.nan))

    @property
    def n_frames(self):
        return int(self.top.shape[0])

    @property
    def visible(self):
        """bool (n,): frames where the person is in view."""
        return np.isfinite(self.top)

    @property
    def whole(self):
        """bool (n,): frames where the whole figure is in view (none of it cut off)."""
        return self.visible & ~self.cut

    def to_json(self):
        """Rounded lists (null where nobody is in view) for the capture document."""
        def listed(a):
            return [None if not np.isfinite(v) else round(float(v), 5) for v in a]
        return {"first_frame": self.first, "aspect": round(self.aspect, 6),
                "contact_x": listed(self.contact[:, 0]), "contact_y": listed(self.contact[:, 1]),
                "top": listed(self.top), "spread": listed(self.spread),
                "width": listed(self.width), "cut": [int(c) for c in self.cut],
                "head_x": listed(self.head_x), "centre_y": listed(self.centre)}

    @classmethod
    def from_json(cls, doc):
        """Inverse of :meth:`to_json`; :class:`InputError` for a malformed document."""
        try:
            arrays = [np.array([np.nan if v is None else float(v) for v in doc[k]])
                      for k in ("contact_x", "contact_y", "top", "spread", "width", "cut")]
            first, aspect = int(doc["first_frame"]), float(doc["aspect"])
            # Tracks written before the head or the centre was kept have none: no lean, and
            # no centre height, is read from them.
            head, centre = (np.array([np.nan if v is None else float(v)
                                      for v in doc.get(key, [None] * len(doc["top"]))])
                            for key in ("head_x", "centre_y"))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(f"the capture's person track is malformed ({exc})") from None
        if len({a.shape for a in arrays + [head, centre]}) != 1:
            raise InputError("the capture's person track has lists of different lengths")
        cx, cy, top, spread, width, cut = arrays
        return cls(first, aspect, np.stack([cx, cy], axis=1), top, spread, width, cut > 0, head,
                   centre)


class TrackRecorder:
    """Collects a :class:`PersonTrack` from consecutive silhouettes (``push`` each)."""

    def __init__(self):
        self.first = None
        self.aspect = None
        self._rows = []

    def push(self, index, mask):
        """Add the silhouette (uint8 or bool, (h, w)) of frame ``index``."""
        if self.first is None:
            self.first = int(index)
        h, w = mask.shape
        self.aspect = h / w
        self._rows.append(_geometry(mask, w))

    def track(self):
        """The track so far; :class:`InputError` when nothing was pushed."""
        if self.first is None:
            raise InputError("no frames were tracked")
        rows = np.array(self._rows, dtype=np.float64).reshape(-1, 8)
        return PersonTrack(self.first, float(self.aspect), rows[:, :2].copy(), rows[:, 2].copy(),
                           rows[:, 3].copy(), rows[:, 4].copy(), rows[:, 5] > 0,
                           rows[:, 6].copy(), rows[:, 7].copy())


def _geometry(mask, width):
    """(contact x, contact y, top, spread, width, cut, head x, centre y) of one
    silhouette, in picture widths."""
    filled = np.asarray(mask) > 0
    per_row = np.count_nonzero(filled, axis=1)
    rows = np.flatnonzero(per_row)
    if rows.size == 0:
        return (np.nan,) * 5 + (0.0, np.nan, np.nan)
    cut = float(filled[0].any() or filled[-1].any() or filled[:, 0].any() or filled[:, -1].any())
    top, bottom = int(rows[0]), int(rows[-1]) + 1     # pixel edges
    height = bottom - top

    def columns(share):
        lowest = filled[max(top, bottom - max(1, int(round(share * height)))):bottom]
        return np.flatnonzero(lowest.any(axis=0))

    touching = columns(CONTACT_SHARE)
    legs = columns(STRIDE_SHARE)
    head = np.flatnonzero(filled[top:top + max(1, int(round(HEAD_SHARE * height)))].any(axis=0))
    x = (touching.min() + touching.max() + 1) / 2.0
    every = np.flatnonzero(filled.any(axis=0))
    centre = float(np.dot(per_row, np.arange(per_row.size) + 0.5)) / float(per_row.sum())
    return (x / width, bottom / width, top / width, (legs.max() + 1 - legs.min()) / width,
            (every.max() + 1 - every.min()) / width, cut, (head.min() + head.max() + 1) / 2.0 / width,
            centre / width)
