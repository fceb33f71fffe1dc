"""A k-means codebook of the eigen-coordinates: the cells approximate search probes.

Why cells and not the B-tree's key ranges: real footage windows lie about as far from
their nearest entry as entries lie from the database's centre, and the key ranges,
compact only in the key's leading coordinates, put a window's nearest entry far down
their order (the 99th percentile past the 600th of 977 ranges at a million entries).
k-means cells are compact in every coordinate: the nearest entry's cell is among the
window's hundred nearest cell centres 99 times in 100 (docs/benchmarks.md, "Index").
The codebook is a vector quantisation of the eigen-coordinates, fitted with the index
and stored beside it, so a database opens without refitting it.

The fit is Lloyd's algorithm on a seeded sample of ``points_per_cell`` points a cell,
started from k-means++ seeds (a start from random points leaves two centres in one
clump and none in another, and Lloyd's steps never move them apart) —
deterministic for the same coordinates, so a merged database gets the codebook a
one-machine build gets.
"""

import numpy as np

from ..errors import InputError, NotFittedError
from ..validation import as_float_matrix, check_positive_int

__all__ = ["CellCodebook", "auto_cells"]

_POINTS_A_CELL = 256   # cells an index gets by default: a cell a quarter-thousand points
_MAX_CELLS = 65536
_ASSIGN_ROWS = 16384   # points assigned at once (their distances: rows × cells floats)
_SEED_POINTS_A_CELL = 8   # sample points a cell the k-means++ seeds are drawn from


def auto_cells(n_points):
    """Default number of cells for ``n_points`` points: one per 256, at least one."""
    return int(min(_MAX_CELLS, max(1, round(n_points / _POINTS_A_CELL))))


class CellCodebook:
    """k-means cells of eigen-coordinates.

    Parameters
    ----------
    n_cells : int or None, default None
        Number of cells; None gives :func:`auto_cells` of the number of points (at
        most one cell a point in any case).
    n_iter : int, default 20
        Lloyd iterations at most (it stops once no sample point changes cell).
    points_per_cell : int, default 50
        Sample size a cell the centres are fitted on.
    seed : int, default 0

    Attributes
    ----------
    centres_ : ndarray of float32, shape (n_cells_, d)
    n_cells_ : int
    """

    def __init__(self, n_cells=None, n_iter=20, points_per_cell=50, seed=0):
        self.n_cells = n_cells
        self.n_iter = n_iter
        self.points_per_cell = points_per_cell
        self.seed = seed

    def fit(self, Y):
        """Fit the centres on a seeded sample of ``Y`` (n, d).

        Returns
        -------
        self
        """
        Y = as_float_matrix(Y, "Y")
        wanted = auto_cells(len(Y)) if self.n_cells is None else check_positive_int(
            self.n_cells, "n_cells")
        n_iter = check_positive_int(self.n_iter, "n_iter")
        per_cell = check_positive_int(self.points_per_cell, "points_per_cell")
        n_cells = min(wanted, len(Y))
        rng = np.random.default_rng(self.seed)
        sample = Y if len(Y) <= per_cell * n_cells else Y[np.sort(
            rng.choice(len(Y), per_cell * n_cells, replace=False))]
        sample = np.ascontiguousarray(sample, dtype=np.float32)
        centres = _spread_seeds(sample, n_cells, rng)
        cell = None
        for _ in range(n_iter):
            new_cell, sq = _nearest(sample, centres)
            if cell is not None and np.array_equal(new_cell, cell):
                break
            cell = new_cell
            centres = _cell_means(sample, cell, sq, centres)
        return self._set(centres)

    def _set(self, centres):
        self.centres_ = np.ascontiguousarray(centres, dtype=np.float32)
        self.n_cells_ = int(self.centres_.shape[0])
        return self

    @classmethod
    def from_centres(cls, centres):
        """A fitted codebook of stored centres (c, d)."""
        centres = as_float_matrix(centres, "centres")
        return cls(n_cells=len(centres))._set(centres)

    def assign(self, Y):
        """Cell of each point of ``Y`` (n, d): the nearest centre, int32 (n,)."""
        if not hasattr(self, "centres_"):
            raise NotFittedError("this CellCodebook is not fitted yet: call fit(Y) first")
        Y = np.asarray(Y)
        if Y.ndim != 2 or Y.shape[1] != self.centres_.shape[1]:
            raise InputError(f"Y must have shape (n, {self.centres_.shape[1]}), got {Y.shape}")
        return _nearest(Y, self.centres_)[0]


def _nearest(points, centres):
    """(nearest centre int32 (n,), squared distance float32 (n,)) of each point, by the
    ‖c‖² − 2p·c + ‖p‖² expansion, a block of rows at a time."""
    c_sq = np.einsum("ij,ij->i", centres, centres)
    cell = np.empty(len(points), np.int32)
    sq = np.empty(len(points), np.float32)
    for s in range(0, len(points), _ASSIGN_ROWS):
        block = np.asarray(points[s:s + _ASSIGN_ROWS], dtype=np.float32)
        d = block @ (-2 * centres.T)
        d += c_sq[None]
        cell[s:s + len(block)] = j = d.argmin(axis=1)
        sq[s:s + len(block)] = d[np.arange(len(block)), j] + np.einsum("ij,ij->i", block, block)
    return cell, sq


def _spread_seeds(sample, n_cells, rng, per_cell=_SEED_POINTS_A_CELL):
    """k-means++ seeds (Arthur & Vassilvitskii 2007): each next seed drawn with
    probability proportional to its squared distance to the seeds so far; drawn from
    ``per_cell`` sample points a cell, which keeps the n_cells sequential steps cheap."""
    pool = sample if len(sample) <= per_cell * n_cells else sample[np.sort(
        rng.choice(len(sample), per_cell * n_cells, replace=False))]
    seeds = [int(rng.integers(len(pool)))]
    nearest = _sq_distances(pool, pool[seeds[0]])
    for _ in range(1, n_cells):
        total = nearest.sum()
        # Fewer distinct points than cells: the rest start on points already seeded
        # (their cells empty out and are given the worst-served points).
        pick = int(rng.integers(len(pool))) if total <= 0 else int(np.searchsorted(
            np.cumsum(nearest), rng.random() * total, side="right").clip(0, len(pool) - 1))
        seeds.append(pick)
        np.minimum(nearest, _sq_distances(pool, pool[pick]), out=nearest)
    return pool[seeds].copy()


def _sq_distances(points, point):
    """Squared distances (n,) float64 from ``points`` (n, d) to one ``point`` (d,)."""
    diff = points - point
    return np.einsum("ij,ij->i", diff, diff, dtype=np.float64)


def _cell_means(sample, cell, sq, centres):
    """The mean of each cell's sample points; a cell left empty takes, in turn, the
    sample points farthest from their own centre (they are worst served)."""
    counts = np.bincount(cell, minlength=len(centres))
    order = np.argsort(cell, kind="stable")
    full = np.flatnonzero(counts)
    sums = np.add.reduceat(sample[order].astype(np.float64), np.cumsum(counts)[full] - counts[full])
    out = centres.copy()
    out[full] = (sums / counts[full, None]).astype(np.float32)
    empty = np.flatnonzero(counts == 0)
    if empty.size:
        out[empty] = sample[np.argsort(-sq, kind="stable")[:empty.size]]
    return out
