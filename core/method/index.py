"""B-tree index of eigen-coordinates with exact nearest-neighbour search (eq. 10).

Points are stored in key order — the key is the quantised eigen-coordinates, see
:class:`~.quantiser.Quantiser` — as leaves of ``leaf_size`` points, one SQLite row a
leaf, under an SQLite index on each leaf's key span, i.e. a real on-disk B-tree
(:mod:`.point_leaves`). Because the key's most significant digit is the first
eigen-coordinate, every group of cells that shares a digit prefix is one contiguous
key range.

Why the search goes beyond the patent's lookup: looking up only the query's
own cell misses the true nearest point whenever it lies across a section
boundary, and with many digits most cells are empty. :meth:`BTreeIndex.search`
instead works the points in key order — a copy read at load and sorted by key,
the order the B-tree stores them in — as key ranges of
``leaf_size`` rows, each with a lower bound on the distance from a query to
anything inside it: all queries of a clip at once, a matrix product per key
range, and only the ranges whose bound is under the k-th distance found (see
:mod:`.block_search`) — the same answer as brute force. ``mode="approximate"``
probes each query's nearest k-means cells instead (:mod:`.cells`,
:mod:`.cell_search`): a second quantisation of the coordinates, fitted with the
index, because key ranges are compact only in the key's leading coordinates.
``mode="cell"`` is the patent's single-cell lookup and goes through SQL.

An earlier search walked the digit-prefix tree best-first, one query at a time.
It stopped after a few ranges on queries near stored points but visited most of
them on real footage windows, which lie about as far from their nearest entry as
entries lie from the database's centre (docs/benchmarks.md, "Index").
"""

import os
import sqlite3

import numpy as np

from ..errors import InputError, NotFittedError
from ..validation import as_float_matrix, check_positive_int
from .block_search import SHORTLIST, BlockSearch, rerank
from .cell_search import CellSearch
from .cells import CellCodebook
from .point_leaves import cell_points, read_point_rows, read_points, write_points
from .quantiser import Quantiser

__all__ = ["BTreeIndex", "brute_force_search", "default_probes"]

_MODES = ("exact", "approximate", "cell")


def default_probes(n_cells):
    """Cells an approximate search probes by default: one in 32, at least 8."""
    return int(min(n_cells, max(8, -(-n_cells // 32))))


def brute_force_search(points, queries, k=1, ids=None):
    """Exact k nearest neighbours by scanning every point (the oracle).

    Parameters
    ----------
    points : array-like, shape (n, d)
    queries : array-like, shape (nq, d)
    k : int
    ids : array-like of int64, shape (n,), optional
        Labels returned instead of row numbers.

    Returns
    -------
    distances : ndarray of float32, shape (nq, k)
        Euclidean distances, ascending; ``inf`` where fewer than k points exist.
    ids : ndarray of int64, shape (nq, k)
        ``-1`` where fewer than k points exist.
    """
    P = as_float_matrix(points, "points")
    Q = as_float_matrix(queries, "queries", n_features=P.shape[1])
    k = check_positive_int(k, "k")
    labels = np.arange(P.shape[0], dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
    kk = min(k, P.shape[0])
    # Candidates from the fast ‖p‖² − 2p·q expansion, then the float64 re-rank.
    shortlist = min(P.shape[0], kk + SHORTLIST)
    pn = np.einsum("ij,ij->i", P, P)
    dist_out = np.full((Q.shape[0], k), np.inf, dtype=np.float32)
    ids_out = np.full((Q.shape[0], k), -1, dtype=np.int64)
    for start in range(0, Q.shape[0], 256):
        q = Q[start:start + 256]
        approx = pn[None, :] - 2.0 * (q @ P.T)
        cand = np.argpartition(approx, shortlist - 1, axis=1)[:, :shortlist]
        sq, rows = rerank(P, q, cand, kk)
        dist_out[start:start + len(q), :kk] = np.sqrt(sq)
        ids_out[start:start + len(q), :kk] = labels[rows]
    return dist_out, ids_out


class BTreeIndex:
    """Nearest-neighbour index over eigen-coordinates, stored in an SQLite B-tree.

    Parameters
    ----------
    n_digits : int, default 8
        K, leading coordinates in the key.
    n_sections : int, default 8
        R, sections per coordinate.
    section_width : float or array-like or None, default None
        L, see :class:`~.quantiser.Quantiser`.
    leaf_size : int, default 1024
        Rows of a key range scanned with one matrix product: fewer rows bound
        tighter, more rows take fewer steps.
    n_head : int, default 48
        Leading coordinates whose box bounds a key range, and whose partial
        distance bounds each point (the rest are bounded by their norm); not
        stored, a search setting.
    n_cells : int or None, default None
        k-means cells approximate search probes; None: one per 256 points
        (:func:`~.cells.auto_cells`).
    path : str, default ":memory:"
        SQLite file that holds the B-tree when the index is built on its own
        (it must not exist yet). A :class:`~.database.MotionDatabase` stores
        its index in its own file instead.

    Attributes
    ----------
    quantiser_ : Quantiser
    connection_ : sqlite3.Connection
    ids_, keys_ : ndarray of int64, shape (n,)
        Point ids and keys, in key order.
    coords_ : ndarray of float32, shape (n, d)
        Coordinates in key order.
    codebook_ : CellCodebook
        The cells of approximate search (fitted at the first one where the points came
        from a file without them).
    """

    def __init__(self, n_digits=8, n_sections=8, section_width=None, leaf_size=1024,
                 path=":memory:", n_head=48, n_cells=None):
        self.n_digits = n_digits
        self.n_sections = n_sections
        self.section_width = section_width
        self.leaf_size = leaf_size
        self.path = path
        self.n_head = n_head
        self.n_cells = n_cells

    def fit(self, Y, ids=None):
        """Quantise the points, store them in the B-tree and load them for search.

        Parameters
        ----------
        Y : array-like, shape (n, d)
            Eigen-coordinates.
        ids : array-like of int, shape (n,), optional
            Unique labels; default ``0 .. n-1``.

        Returns
        -------
        self
        """
        check_positive_int(self.leaf_size, "leaf_size")
        Y = as_float_matrix(Y, "Y")
        ids = np.arange(Y.shape[0], dtype=np.int64) if ids is None else np.asarray(ids, np.int64)
        if ids.shape != (Y.shape[0],) or np.unique(ids).size != ids.size:
            raise InputError(f"ids must be {Y.shape[0]} unique integers")
        if self.path != ":memory:" and os.path.exists(self.path):
            raise InputError(f"index file {self.path!r} already exists; choose a new path")
        quantiser = Quantiser(self.n_digits, self.n_sections, self.section_width).fit(Y)
        conn = sqlite3.connect(self.path)
        with conn:
            write_points(conn, "points", ids, quantiser.keys(Y), Y, self.leaf_size)
        self.load(conn, "points", quantiser, Y.shape[1])
        self.point_cells()   # fitted on the points in key order, as a file without them is
        return self

    def load(self, conn, table, quantiser, n_dims, rows=False, cells=None):
        """Attach to points already stored in ``table`` of an open SQLite database: as
        leaves (:mod:`.point_leaves`), or a row a point (``rows``: files of schema 2).
        ``cells``: the stored (codebook, cell of each id 0..n-1), or None where the
        file has none (fitted at the first approximate search)."""
        self.quantiser_ = quantiser
        self.connection_ = conn
        self.table_, self.point_rows_ = table, bool(rows)
        self.ids_, self.keys_, self.coords_ = (read_point_rows if rows else read_points)(
            conn, table, n_dims)
        self.n_features_in_ = int(n_dims)
        self.leaf_size_ = check_positive_int(self.leaf_size, "leaf_size")
        check_positive_int(self.n_head, "n_head")
        self._stored_cells = cells
        for fitted in ("codebook_", "cells_"):   # of points this index held before
            self.__dict__.pop(fitted, None)
        self._blocks = self._cell_search = None
        return self

    def block_search(self):
        """The key ranges' bounds (:class:`~.block_search.BlockSearch`), made at the first
        search: opening a database does not wait for them."""
        if self._blocks is None:
            self._blocks = BlockSearch(self.coords_, self.leaf_size_, self.n_head)
        return self._blocks

    def point_cells(self):
        """(codebook, cell (n,) int32 of each point in key order), fitted here if the
        points came without them (a file of schema 3 or older)."""
        if hasattr(self, "codebook_"):
            return self.codebook_, self.cells_
        if self._stored_cells is not None:   # by entry id; the file's ids are checked by now
            self.codebook_, self.cells_ = self._stored_cells[0], self._stored_cells[1][self.ids_]
        else:
            self.codebook_ = CellCodebook(self.n_cells).fit(self.coords_)
            self.cells_ = self.codebook_.assign(self.coords_)
        return self.codebook_, self.cells_

    def stored_cell_count(self):
        """Cells of approximate search this index holds without fitting them (fitted or
        read from its file), or None where the first approximate search will fit them."""
        if hasattr(self, "codebook_"):
            return self.codebook_.n_cells_
        stored = getattr(self, "_stored_cells", None)   # None too before fit or load
        return None if stored is None else stored[0].n_cells_

    def cell_search(self):
        """The points held cell by cell (:class:`~.cell_search.CellSearch`), made at the
        first approximate search."""
        if self._cell_search is None:
            codebook, cells = self.point_cells()
            self._cell_search = CellSearch(self.coords_, cells, codebook.centres_)
        return self._cell_search

    @property
    def ntotal(self):
        """Number of stored points."""
        return int(self.ids_.size) if hasattr(self, "ids_") else 0

    def search(self, queries, k=1, mode="exact", n_probe=None):
        """k nearest stored points of each query.

        Parameters
        ----------
        queries : array-like, shape (nq, d) or (d,)
        k : int, default 1
        mode : {"exact", "approximate", "cell"}, default "exact"
            ``exact`` returns the brute-force answer; ``approximate`` scans
            only the points of each query's ``n_probe`` nearest k-means cells;
            ``cell`` is the patent's lookup of the query's own cell only.
        n_probe : int or None, default None
            Cells ``approximate`` mode probes a query; None: :func:`default_probes`.

        Returns
        -------
        distances : ndarray of float32, shape (nq, k)
            Euclidean distances, ascending; ``inf`` pads missing neighbours.
        ids : ndarray of int64, shape (nq, k)
            ``-1`` pads missing neighbours.
        """
        if not hasattr(self, "ids_"):
            raise NotFittedError("this BTreeIndex is empty: call fit(Y) first")
        if mode not in _MODES:
            raise InputError(f"mode must be one of {_MODES}, got {mode!r}")
        k = check_positive_int(k, "k")
        if mode == "approximate" and n_probe is not None:
            n_probe = check_positive_int(n_probe, "n_probe")
        Q = np.atleast_2d(queries) if np.ndim(queries) == 1 else queries
        Q = as_float_matrix(Q, "queries", n_features=self.n_features_in_)
        dist_out = np.full((Q.shape[0], k), np.inf, dtype=np.float32)
        ids_out = np.full((Q.shape[0], k), -1, dtype=np.int64)
        if mode != "cell":
            if mode == "exact":
                sq, rows = self.block_search().search(Q, k)
            else:
                search = self.cell_search()
                sq, rows = search.search(Q, k, n_probe or default_probes(search.centres.shape[1]))
            found = rows >= 0
            dist_out[found] = np.sqrt(sq[found])
            ids_out[found] = self.ids_[rows[found]]
            return dist_out, ids_out
        for row, q in enumerate(Q):
            d, i = self._search_cell(q, k)
            dist_out[row, :d.size] = np.sqrt(d)
            ids_out[row, :i.size] = i
        return dist_out, ids_out

    def _search_cell(self, q, k):
        key = int(self.quantiser_.keys(q[None, :])[0])
        ids, pts = cell_points(self.connection_, self.table_, key, self.n_features_in_,
                               self.point_rows_)
        if not ids.size:
            return np.empty(0), np.empty(0, np.int64)
        diff = (pts - q).astype(np.float64)
        dist = np.einsum("ij,ij->i", diff, diff)
        order = np.argsort(dist, kind="stable")[:k]
        return dist[order], ids[order]
