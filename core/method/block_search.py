"""Batched nearest-neighbour search over the B-tree's key ranges, distances by BLAS.

Why not the best-first walk :class:`~.index.BTreeIndex` had, one query at a time: real
footage windows lie about as far from their nearest entry as entries lie from the
database's centre, so per-digit bounds stop almost nothing and the walk visited most
key ranges one Python step at a time — slower than brute force. Here the points, in
key order, are cut into *blocks* of ``block_size`` consecutive rows: each block is one
key range and, because keys put the leading eigen-coordinates first, a compact one.
All queries of a batch are worked block by block, a matrix product per block for the
queries that still need it. A query skips a block when either lower bound on its
distance to every point there passes the k-th distance it has found:

- the block's bound: the gap to the box of its points on the leading ``n_head``
  coordinates, plus the gap between the query's and the points' norms over the rest
  (the reverse triangle inequality) — no product at all;
- the points' own bounds: their distance over the leading ``n_head`` coordinates only
  (eigen-coordinates come in order of variance: 48 of 144 hold three quarters of it), a
  product a third the size of the full one. It is not thrown away: a query that must
  see the block adds the product over the remaining coordinates to it.

Each query first takes its ``seed_blocks`` best-bound blocks, which gives it a k-th
distance; then every block is scanned unless a bound rules it out. No point of a
skipped block can be nearer than the k-th found, so the answer is brute force's.
(Approximate search does not scan key ranges: it probes k-means cells,
:mod:`.cell_search`.) Shortlists are ranked by the fast ‖p‖² − 2p·q + ‖q‖² expansion
and re-ranked in float64, as :func:`~.index.brute_force_search` does.

Where the time goes (a million entries, real queries): the two products are most of
it, so the rest is kept out of their way — the −2 folded into the queries once, queries
worked a thousand at a time (a Python step per block and batch, not per 256 queries),
block bounds a few queries at a time in place, and a shortlist merge that gathers only
the values that enter a shortlist (few, after the first blocks).
"""

import numpy as np

__all__ = ["BlockSearch", "SHORTLIST", "rerank"]

SHORTLIST = 16      # extra candidates kept for the float64 re-rank
_BOUND_ROWS = 16     # queries whose block bounds are worked at once
_QUERY_BATCH = 1024  # queries worked together (their bounds: batch × blocks floats)


class BlockSearch:
    """Block bounds over points stored in key order, and searches over them.

    Parameters
    ----------
    coords : ndarray of float32, shape (n, d)
        Points in key order.
    block_size : int
        Rows per block (a key range).
    n_head : int
        Leading coordinates bounded by a box (and by each point's partial distance);
        the rest by their norm.
    """

    def __init__(self, coords, block_size=1024, n_head=48):
        self.coords = coords
        n, d = coords.shape
        self.n_head = min(int(n_head), d)
        self.starts = np.arange(0, n, block_size)
        self.ends = np.minimum(self.starts + block_size, n)
        head, tail = coords[:, :self.n_head], coords[:, self.n_head:]
        head_sq = np.einsum("ij,ij->i", head, head, dtype=np.float64)
        tail_sq = np.einsum("ij,ij->i", tail, tail, dtype=np.float64)
        self.sq_norms = (head_sq + tail_sq).astype(np.float32)
        self.head_sq = head_sq.astype(np.float32)
        tail_norms = np.sqrt(tail_sq)
        box_lo, box_hi = _block_extremes(head, self.starts, self.ends)
        self.box_mid, self.box_half = (box_lo + box_hi) / 2, (box_hi - box_lo) / 2
        self.tail_lo = np.minimum.reduceat(tail_norms, self.starts)
        self.tail_hi = np.maximum.reduceat(tail_norms, self.starts)

    @property
    def nbytes(self):
        """Memory this search adds to the points (norms and block bounds)."""
        return sum(a.nbytes for a in (self.sq_norms, self.head_sq, self.box_mid, self.box_half,
                                      self.tail_lo, self.tail_hi, self.starts, self.ends))

    def bounds(self, queries):
        """Squared lower bounds (nq, n_blocks) float32 from each query to each block."""
        h = self.n_head
        q_tail = np.sqrt(np.einsum("ij,ij->i", queries[:, h:], queries[:, h:]))[:, None]
        tail_gap = np.maximum(self.tail_lo[None] - q_tail, 0) + np.maximum(q_tail - self.tail_hi[None], 0)
        out = (tail_gap * tail_gap).astype(np.float32)
        for s in range(0, queries.shape[0], _BOUND_ROWS):
            # The gap to a box is |q - mid| - half where positive; worked in place, a few
            # queries at a time, so the (queries, blocks, n_head) temporary stays small.
            gap = queries[s:s + _BOUND_ROWS, None, :h] - self.box_mid[None]
            np.abs(gap, out=gap)
            gap -= self.box_half[None]
            np.maximum(gap, 0, out=gap)
            out[s:s + _BOUND_ROWS] += np.einsum("qbj,qbj->qb", gap, gap)
        return out

    def search(self, queries, k, seed_blocks=2):
        """Squared distances (nq, k) float64 and rows (nq, k) int64 of each query's k
        nearest. Missing neighbours (fewer than k points) are ``inf`` and ``-1``."""
        queries = np.ascontiguousarray(queries, dtype=np.float32)
        dist = np.full((queries.shape[0], k), np.inf)
        rows = np.full((queries.shape[0], k), -1, dtype=np.int64)
        for s in range(0, queries.shape[0], _QUERY_BATCH):
            batch = queries[s:s + _QUERY_BATCH]
            dist[s:s + len(batch)], rows[s:s + len(batch)] = self._search_batch(
                batch, k, seed_blocks)
        return dist, rows

    def _search_batch(self, queries, k, seed_blocks):
        n_blocks = self.starts.size
        bounds = self.bounds(queries)
        rank = np.empty(bounds.shape, dtype=np.int64)
        np.put_along_axis(rank, np.argsort(bounds, axis=1, kind="stable"),
                          np.arange(n_blocks)[None, :], axis=1)
        block_order = np.argsort(bounds.min(axis=0), kind="stable")
        best = _Shortlist(queries, min(k + SHORTLIST, self.coords.shape[0]), k)
        first = min(seed_blocks, n_blocks)
        self._scan(queries, best, rank < first, block_order)
        # Every other block whose bound is under the k-th distance found (it only
        # shrinks): the points it skips could not enter the answer.
        self._scan(queries, best, rank >= first, block_order, bounds)
        return best.exact(self.coords, k)

    def _scan(self, queries, best, allowed, block_order, bounds=None):
        """Scan each block for the queries allowed it and, given ``bounds``, whose k-th
        distance so far is not under the block's bound nor under every point's own bound."""
        h = self.n_head
        q_head_sq = np.einsum("ij,ij->i", queries[:, :h], queries[:, :h])
        minus2q = -2.0 * queries     # the products come out as the expansion's cross term
        for b in block_order:
            mask = allowed[:, b]
            if bounds is not None:
                mask &= bounds[:, b] <= best.kth
            who = np.flatnonzero(mask)
            if who.size == 0:
                continue
            lo, hi = self.starts[b], self.ends[b]
            if bounds is None:
                approx = minus2q[who] @ self.coords[lo:hi].T
                approx += self.sq_norms[None, lo:hi]
            else:
                who, approx = self._points_may_beat(minus2q, who, lo, hi, q_head_sq, best)
                if who.size == 0:
                    continue
            best.merge(who, approx, lo)

    def _points_may_beat(self, minus2q, who, lo, hi, q_head_sq, best):
        """(queries, expansions): of the queries ``who`` those with a point of rows lo:hi
        whose own bound — its distance over the leading n_head coordinates, a third of
        the work of the full distance — is under their k-th distance, and their
        expansions ‖p‖² − 2p·q over the rows: that partial product plus the rest."""
        h = self.n_head
        head = minus2q[who, :h] @ self.coords[lo:hi, :h].T
        head += self.head_sq[None, lo:hi]
        bound = head.min(axis=1) + q_head_sq[who]
        may = bound * (1 - 1e-4) - 1e-4 * self.head_sq[lo:hi].max() <= best.kth[who]
        if not may.any():
            return who[:0], head[:0]
        who, approx = who[may], head[may]
        approx += minus2q[who, h:] @ self.coords[lo:hi, h:].T
        approx += self.sq_norms[None, lo:hi] - self.head_sq[None, lo:hi]
        return who, approx


def _block_extremes(values, starts, ends):
    """(lowest, highest) (n_blocks, d) of each block of rows of ``values`` (n, d): a block
    at a time (``reduceat`` over the strided leading columns of a million rows took
    0.44 s, this 0.12 s)."""
    lo = np.empty((starts.size, values.shape[1]), values.dtype)
    hi = np.empty_like(lo)
    for b, (start, end) in enumerate(zip(starts, ends)):
        block = values[start:end]
        block.min(axis=0, out=lo[b])
        block.max(axis=0, out=hi[b])
    return lo, hi


class _Shortlist:
    """Per query the ``size`` best rows by the expansion ‖p‖² − 2p·q (‖q‖² added for bounds)."""

    def __init__(self, queries, size, k):
        self.queries = queries
        self.size, self.k = size, k
        self.q_norms = np.einsum("ij,ij->i", queries, queries, dtype=np.float64)
        self.partial = np.full((queries.shape[0], size), np.inf, dtype=np.float32)
        self.rows = np.full((queries.shape[0], size), -1, dtype=np.int64)
        self.kth = np.full(queries.shape[0], np.inf)   # k-th squared distance, with slack

    def merge(self, who, approx, offset):
        """Merge the expansions ``approx`` (len(who), m) of rows offset.. into the
        shortlists of the queries ``who``. Only values under a shortlist's worst can
        enter it — few in most blocks — so only those are gathered and partitioned."""
        worst = self.partial[who].max(axis=1)
        some = approx.min(axis=1) < worst
        if not some.any():
            return
        who, approx = who[some], approx[some]
        enter = approx < worst[some, None]
        counts = np.count_nonzero(enter, axis=1)
        width = int(counts.max())
        r, c = np.nonzero(enter)
        place = np.arange(r.size) - np.repeat(np.cumsum(counts) - counts, counts)
        new_d = np.full((who.size, width), np.inf, dtype=np.float32)
        new_r = np.full((who.size, width), -1, dtype=np.int64)
        new_d[r, place], new_r[r, place] = approx[r, c], c + offset
        cand_d = np.concatenate([self.partial[who], new_d], axis=1)
        cand_r = np.concatenate([self.rows[who], new_r], axis=1)
        keep = np.argpartition(cand_d, self.size - 1, axis=1)[:, :self.size]
        cand_d, cand_r = np.take_along_axis(cand_d, keep, 1), np.take_along_axis(cand_r, keep, 1)
        self.partial[who], self.rows[who] = cand_d, cand_r
        if self.size >= self.k:   # else there are fewer points than k: nothing is ruled out
            # The expansion is float32: its rounding (relative to the norms) is allowed for.
            kth = np.partition(cand_d, self.k - 1, axis=1)[:, self.k - 1] + self.q_norms[who]
            self.kth[who] = kth + 1e-4 * (np.abs(kth) + self.q_norms[who]) + 1e-6

    def exact(self, coords, k):
        """Float64 re-rank: squared distances (nq, k) and rows (nq, k)."""
        return rerank(coords, self.queries, self.rows, k)


def rerank(points, queries, rows, k):
    """The k nearest of each query's candidate ``rows`` (nq, m) of ``points`` by float64
    distance — the fast ‖p‖² − 2p·q expansion cancels badly for near neighbours, so it
    only shortlists. Returns squared distances (nq, k) float64 and rows (nq, k) int64;
    candidates ``-1`` and missing neighbours are ``inf`` and ``-1``."""
    found = rows >= 0
    safe = np.where(found, rows, 0)
    diff = points[safe].astype(np.float64) - queries[:, None, :].astype(np.float64)
    sq = np.where(found, np.einsum("ijk,ijk->ij", diff, diff), np.inf)
    order = np.argsort(sq, axis=1, kind="stable")[:, :k]
    dist = np.take_along_axis(sq, order, 1)
    best = np.where(np.isfinite(dist), np.take_along_axis(rows, order, 1), -1)
    if dist.shape[1] < k:
        pad = k - dist.shape[1]
        dist = np.pad(dist, ((0, 0), (0, pad)), constant_values=np.inf)
        best = np.pad(best, ((0, 0), (0, pad)), constant_values=-1)
    return dist, best
