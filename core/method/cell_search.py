"""Approximate nearest-neighbour search over k-means cells, a batch of queries at once.

Each query probes the ``n_probe`` cells (:mod:`.cells`) whose centres are nearest it.
The points are held cell by cell, each row with its squared norm appended, so one
matrix product per cell, over the queries that probe it, gives the ‖p‖² − 2p·q
expansion at once (queries as ``[-2q, 1]``). Each (query, cell) pair keeps its k best
rows; each query's k + :data:`~.block_search.SHORTLIST` best of those are re-ranked in
float64, as the exact search does (:func:`~.block_search.rerank`).

Why not faiss-style one query at a time: on a million entries the per-query work is a
few hundred rows of a few hundred cells; done a query at a time it is Python steps,
done by cell it is a few thousand BLAS products a batch (faiss ``IndexIVFFlat`` on the
same cells, a query at a time, took 2.84 ms a query where this takes about 0.35 ms).
"""

import numpy as np

from .block_search import SHORTLIST, rerank

__all__ = ["CellSearch"]

_QUERY_BATCH = 2048   # queries worked together (their centre distances: batch × cells)


class CellSearch:
    """Points held cell by cell, searched over each query's nearest cells.

    Parameters
    ----------
    coords : ndarray of float32, shape (n, d)
        The index's points, in its own order (rows returned refer to it).
    cells : ndarray of int, shape (n,)
        Cell of each point.
    centres : ndarray of float32, shape (c, d)
    """

    def __init__(self, coords, cells, centres):
        self.coords = coords
        self.order = np.argsort(cells, kind="stable")
        n, d = coords.shape
        self.points = np.empty((n, d + 1), np.float32)
        self.points[:, :d] = coords[self.order]
        self.points[:, d] = np.einsum("ij,ij->i", self.points[:, :d], self.points[:, :d],
                                      dtype=np.float64)
        self.starts = np.searchsorted(np.asarray(cells)[self.order], np.arange(len(centres) + 1))
        self.centres = np.empty((d + 1, len(centres)), np.float32)
        self.centres[:d] = centres.T
        self.centres[d] = np.einsum("ij,ij->i", centres, centres, dtype=np.float64)

    @property
    def nbytes(self):
        """Memory this search holds beyond the index's points."""
        return self.points.nbytes + self.order.nbytes + self.starts.nbytes + self.centres.nbytes

    def search(self, queries, k, n_probe):
        """Squared distances (nq, k) float64 and rows (nq, k) int64 of each query's k
        nearest among the points of its ``n_probe`` nearest cells; ``inf`` and ``-1``
        where they hold fewer than k."""
        queries = np.ascontiguousarray(queries, dtype=np.float32)
        n_probe = min(int(n_probe), self.centres.shape[1])
        dist = np.full((len(queries), k), np.inf)
        rows = np.full((len(queries), k), -1, dtype=np.int64)
        for s in range(0, len(queries), _QUERY_BATCH):
            batch = queries[s:s + _QUERY_BATCH]
            candidates = self._candidates(batch, k, n_probe)
            dist[s:s + len(batch)], rows[s:s + len(batch)] = rerank(self.coords, batch, candidates, k)
        return dist, rows

    def _candidates(self, queries, k, n_probe):
        """Rows (nq, m) of each query's best candidates by the expansion, ``-1`` padded."""
        lifted = np.empty((len(queries), queries.shape[1] + 1), np.float32)
        lifted[:, :-1] = -2 * queries
        lifted[:, -1] = 1
        probe = self._probes(lifted, n_probe).ravel()
        pairs = np.argsort(probe, kind="stable")    # (query, cell) pairs, cell by cell
        who_all = pairs // n_probe
        bounds = np.searchsorted(probe[pairs], np.arange(self.centres.shape[1] + 1))
        pool_d = np.full((probe.size, k), np.inf, np.float32)
        pool_r = np.full((probe.size, k), -1, np.int64)
        for c in np.flatnonzero(bounds[1:] > bounds[:-1]):
            lo, hi = self.starts[c], self.starts[c + 1]
            if lo == hi:
                continue
            here = pairs[bounds[c]:bounds[c + 1]]
            expansion = lifted[who_all[bounds[c]:bounds[c + 1]]] @ self.points[lo:hi].T
            m = min(k, hi - lo)
            if m == 1:   # most searches: k = 1, or one point in the cell
                best = expansion.argmin(axis=1)
                pool_d[here, 0] = expansion[np.arange(here.size), best]
                pool_r[here, 0] = best + lo
                continue
            best = np.argpartition(expansion, m - 1, axis=1)[:, :m]
            pool_d[here, :m] = np.take_along_axis(expansion, best, 1)
            pool_r[here, :m] = best + lo
        pool_d = pool_d.reshape(len(queries), -1)
        pool_r = pool_r.reshape(len(queries), -1)
        size = min(k + SHORTLIST, pool_d.shape[1])
        keep = np.argpartition(pool_d, size - 1, axis=1)[:, :size]
        kept = np.take_along_axis(pool_r, keep, 1)
        return np.where(kept >= 0, self.order[np.maximum(kept, 0)], -1)

    def _probes(self, lifted, n_probe):
        """(nq, n_probe) cells of nearest centres of each query."""
        centre_d = lifted @ self.centres
        if n_probe >= centre_d.shape[1]:
            return np.broadcast_to(np.arange(centre_d.shape[1]), centre_d.shape).copy()
        return np.argpartition(centre_d, n_probe - 1, axis=1)[:, :n_probe]
