"""Match a motion template against a database: nearest motion, or "unknown".

The patent accepts the nearest database point when its distance is smaller
than a threshold; otherwise the motion is not one the database knows. Here
that answer is first-class (``motion == "unknown"``), and so is a clip with no
motion at all (``motion == "still"``). The threshold is the nearest motion's
own where the database stores one (:func:`view_thresholds`, what a build
calibrates on its camera ring), else the database's one for all motions.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError, StillMotionError
from ..validation import check_positive_int

__all__ = ["UNKNOWN", "STILL", "SEARCH_MODES", "Match", "Matcher", "check_search_mode",
           "calibrate_threshold", "view_threshold", "view_thresholds"]

UNKNOWN = "unknown"
STILL = "still"
SEARCH_MODES = ("exact", "approximate")   # the index searches matching may use
# How far apart two views must be for one to calibrate the other's threshold (degrees). A
# threshold says how far footage may lie from the nearest entry, which depends on the
# person and the camera, not on how finely the ring samples views: calibrated on each
# entry's nearest *other* view, a denser ring shrank every threshold (the fall's 0.666 ->
# 0.504 with four elevations) and lost most Le2i falls (docs/benchmarks.md). 30° is the
# default ring's step, so its thresholds are the same either way.
CALIBRATION_DEG = 30.0


@dataclass(frozen=True)
class Match:
    """Result of matching one template.

    Attributes
    ----------
    motion : str
        Motion id of the nearest entry if accepted, else ``"unknown"``;
        ``"still"`` when the clip did not move.
    view : tuple of (float, float) or None
        (azimuth_deg, elevation_deg) of the nearest entry; None for "still".
    distance : float
        Euclidean distance in the eigenspace to the nearest entry (0.0 for "still").
    accepted : bool
        ``distance < threshold`` (True for "still").
    threshold : float
        The acceptance distance applied: the nearest motion's (``inf`` when
        none is set, 0.0 for "still").
    candidates : tuple of (str, float)
        Best distance of each motion among the nearest entries, ascending.
    nearest : str
        Motion id of the nearest entry, even when not accepted ("" for "still").
    entry_id : int
        Row of the nearest entry in ``database.entries`` (-1 for "still").
    margin : float
        How much farther the nearest entry of any *other* motion is than the
        nearest entry (its distance, or when every retrieved neighbour shows the
        same motion the farthest neighbour's, a lower bound); a confidence.
    horizon : float
        Distance of the farthest entry retrieved: every motion missing from
        ``candidates`` is at least this far (0.0 for "still").
    """

    motion: str
    view: tuple | None
    distance: float
    accepted: bool
    candidates: tuple
    threshold: float = 0.0
    nearest: str = ""
    entry_id: int = -1
    margin: float = 0.0
    horizon: float = 0.0


def check_search_mode(mode):
    """``mode`` if it is a search mode matching may use, else :class:`InputError`."""
    if mode not in SEARCH_MODES:
        raise InputError(f"mode must be 'exact' or 'approximate', got {mode!r}")
    return mode


class Matcher:
    """Nearest-motion classifier over a :class:`~.database.MotionDatabase`.

    Parameters
    ----------
    database : MotionDatabase
    threshold : float or None
        Acceptance distance for every motion. None uses the database's: the
        nearest motion's own (``database.motion_thresholds``), else
        ``database.threshold``; if neither is set, every nearest motion is
        accepted.
    n_neighbours : int, default 32
        Entries retrieved per query; the candidate list is drawn from them.
    mode : {"exact", "approximate"}, default "exact"
        Index search mode.
    """

    def __init__(self, database, threshold=None, n_neighbours=32, mode="exact"):
        self.database = database
        self.threshold = threshold
        self.n_neighbours = n_neighbours
        self.mode = mode

    @property
    def threshold_(self):
        """The global acceptance distance in force (``inf`` when none is set)."""
        t = self.threshold if self.threshold is not None else self.database.threshold
        return float("inf") if t is None else float(t)

    def threshold_for(self, motion):
        """The acceptance distance applied when ``motion`` is the nearest (``inf``: none)."""
        if self.threshold is None and motion in self.database.motion_thresholds:
            return float(self.database.motion_thresholds[motion])
        return self.threshold_

    def match(self, template):
        """Match one template vector of shape (n_features,)."""
        return self.match_many(np.asarray(template)[None, :])[0]

    def match_many(self, templates):
        """Match template vectors of shape (n, n_features); returns a list of Match."""
        k = check_positive_int(self.n_neighbours, "n_neighbours")
        check_search_mode(self.mode)
        coords = self.database.project(templates)
        dist, ids = self.database.index.search(coords, k=min(k, len(self.database)), mode=self.mode)
        return [self._result(d, i) for d, i in zip(dist, ids)]

    def match_silhouettes(self, silhouettes):
        """Template a silhouette clip with the database's parameters, then match it."""
        try:
            vec = self.database.template.transform(silhouettes)
        except StillMotionError:
            return Match(STILL, None, 0.0, True, ())
        return self.match(vec)

    def _result(self, dist, ids):
        entries = self.database.entries
        best = {}
        for d, i in zip(dist, ids):
            if i >= 0:
                best.setdefault(entries[i].motion, float(d))
        nearest = entries[ids[0]]
        threshold = self.threshold_for(nearest.motion)
        accepted = float(dist[0]) < threshold
        others = [d for m, d in best.items() if m != nearest.motion]
        valid = dist[ids >= 0]
        runner_up = others[0] if others else float(valid[-1])
        return Match(
            motion=nearest.motion if accepted else UNKNOWN,
            view=(nearest.azimuth_deg, nearest.elevation_deg),
            distance=float(dist[0]),
            accepted=accepted,
            candidates=tuple(best.items()),
            threshold=threshold,
            nearest=nearest.motion,
            entry_id=int(ids[0]),
            margin=runner_up - float(dist[0]),
            horizon=float(valid[-1]),
        )


def calibrate_threshold(known, unknown=None, quantile=0.95):
    """Choose the acceptance distance from held-out match distances.

    Parameters
    ----------
    known : array-like of float, shape (n,)
        Nearest-entry distances of held-out clips of motions the database
        contains (they should be accepted).
    unknown : array-like of float, shape (m,), optional
        Distances of clips of motions it does not contain (should be rejected).
    quantile : float, default 0.95
        With ``known`` alone: the threshold accepts this fraction of them.

    Returns
    -------
    float
        With both sets, the threshold that maximises Youden's J
        (accepted known rate − accepted unknown rate), placed midway between
        neighbouring distances.
    """
    pos = _distances(known, "known")
    if not 0.0 < float(quantile) <= 1.0:
        raise InputError(f"quantile must be in (0, 1], got {quantile}")
    if unknown is None:
        # Just above the quantile so that "distance < threshold" accepts it.
        return float(np.nextafter(np.quantile(pos, quantile), np.inf))
    neg = _distances(unknown, "unknown")
    values = np.unique(np.concatenate([pos, neg]))
    cuts = np.concatenate([(values[:-1] + values[1:]) / 2.0, [np.nextafter(values[-1], np.inf)]])
    tpr = (pos[None, :] < cuts[:, None]).mean(axis=1)
    fpr = (neg[None, :] < cuts[:, None]).mean(axis=1)
    return float(cuts[int(np.argmax(tpr - fpr))])


def view_threshold(coordinates, entries, quantile=0.95):
    """Acceptance distance calibrated on the database itself, with no footage.

    For every entry, the distance to the nearest entry of the same motion
    filmed from a view :data:`CALIBRATION_DEG` or more away (azimuth or
    elevation): how far footage may land from the ring, on a scale that does
    not shrink as the ring grows denser. The threshold accepts
    ``quantile`` of them (:func:`calibrate_threshold`); a clip farther than
    that from every entry shows no motion the database knows.

    Parameters
    ----------
    coordinates : array-like of float, shape (n, k)
        Eigen-coordinates of the entries (what the index measures).
    entries : sequence of Entry, length n
    quantile : float, default 0.95

    Returns
    -------
    float or None
        None when no motion has two views (nothing to calibrate on).
    """
    spreads = _view_spreads(coordinates, entries)
    nearest = np.concatenate(list(spreads.values())) if spreads else np.empty(0)
    if not nearest.size:
        return None
    return calibrate_threshold(nearest, quantile=quantile)


def view_thresholds(coordinates, entries, quantile=0.95):
    """One ring-calibrated acceptance distance per motion (:func:`view_threshold` per motion).

    Motions spread differently over the ring: a walk seen from the side and
    from the front are far apart, a fall's views are close. One threshold for
    all is set by the widest-spread motions and accepts near-misses of the
    compact ones; a threshold per motion accepts ``quantile`` of each motion's
    own between-view distances.

    Parameters
    ----------
    coordinates : array-like of float, shape (n, k)
    entries : sequence of Entry, length n
    quantile : float, default 0.95

    Returns
    -------
    dict of str to float
        Motion id → threshold; motions filmed from one view only are absent
        (the matcher falls back to the database's global threshold for them).
    """
    return {motion: calibrate_threshold(d, quantile=quantile)
            for motion, d in _view_spreads(coordinates, entries).items() if d.size}


def _view_spreads(coordinates, entries):
    """Motion id → distances of each entry to its motion's nearest entry filmed from a view
    at least :data:`CALIBRATION_DEG` away (:func:`view_separation`; the nearest other view
    where the ring has none that far)."""
    X = np.asarray(coordinates, dtype=np.float64)
    if X.ndim != 2 or X.shape[0] != len(entries):
        raise InputError(f"coordinates of shape {X.shape} do not match {len(entries)} entries")
    motions = np.array([e.motion for e in entries])
    views = np.array([(e.azimuth_deg, e.elevation_deg) for e in entries], dtype=np.float64)
    spreads = {}
    for motion in np.unique(motions):
        idx = np.flatnonzero(motions == motion)
        d = np.linalg.norm(X[idx, None, :] - X[None, idx, :], axis=2)
        apart = view_separation(views[idx, None, :], views[None, idx, :])
        far = apart >= CALIBRATION_DEG - 1e-6
        other = far if far.any() else apart > 0
        d = np.where(other, d, np.inf).min(axis=1)
        spreads[str(motion)] = d[np.isfinite(d)]
    return spreads


def view_separation(a, b):
    """Degrees between ring views ``a`` and ``b`` (..., 2) of (azimuth, elevation): the larger
    of the azimuth difference (wrapped to 0-180) and the elevation difference, so that a
    camera step of the default ring, 30° around or 30° up, is 30° either way."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    around = np.abs((a[..., 0] - b[..., 0] + 180.0) % 360.0 - 180.0)
    return np.maximum(around, np.abs(a[..., 1] - b[..., 1]))


def _distances(values, name):
    arr = np.asarray(values, dtype=np.float64).reshape(-1)
    if arr.size == 0:
        raise InputError(f"{name} distances are empty: need at least one held-out match")
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise InputError(f"{name} distances must be finite and non-negative")
    return arr
