"""Approximate search over k-means cells, a prototype against hnswlib (issue 18).

Not the index in ``core/``: a measurement of whether a partition of the eigen-coordinates
can reach recall 0.99 on real queries as fast as hnswlib. Each query probes the ``nprobe``
cells whose centres are nearest; all queries are worked in one batch, one matrix product
per cell for the queries that probe it. On the million-entry database of ``bench/index``
and the capture windows of one Le2i room; one thread (run with
``OPENBLAS_NUM_THREADS=1``). Prints where the true nearest entry's cell ranks, and
recall and milliseconds a query for each ``nprobe`` and for hnswlib (at the smallest
``ef`` whose recall reaches 0.99, as ``bench/index`` measures it).

    python -m bench.index_cells --room Home_02 --cells 4096 --nprobe 96 128 --hnsw
"""

import argparse

import numpy as np

from bench import index_data
from bench.index import faiss_flat, hnsw_row, timed


def coarse_cells(points, n_cells, seed=0):
    """(centres (c, d) float32, cell of each point (n,)): faiss's k-means, seeded, on 50
    points a cell."""
    import faiss

    faiss.omp_set_num_threads(1)
    rng = np.random.default_rng(seed)
    sample = points[rng.choice(len(points), min(len(points), 50 * n_cells), replace=False)]
    kmeans = faiss.Kmeans(points.shape[1], n_cells, niter=20, seed=seed, verbose=False)
    kmeans.train(sample)
    centres = kmeans.centroids.astype(np.float32)
    return centres, faiss_flat(centres, faiss).search(points, 1)[1][:, 0]


class CellSearch:
    """Points stored cell by cell; a batch of queries searched over their nearest cells."""

    def __init__(self, points, centres, cells):
        self.centres = centres
        self.order = np.argsort(cells, kind="stable")
        self.points = points[self.order]
        self.starts = np.searchsorted(cells[self.order], np.arange(len(centres) + 1))
        self.sq_norms = np.einsum("ij,ij->i", self.points, self.points)

    def centre_distances(self, queries):
        """(nq, cells) squared distances to the cell centres, less each query's own norm
        (which does not change their order)."""
        return -2 * queries @ self.centres.T + (self.centres ** 2).sum(1)[None]

    def search(self, queries, nprobe):
        """The nearest point's id (nq,) of each query among its ``nprobe`` nearest cells."""
        probe = np.argpartition(self.centre_distances(queries), nprobe, axis=1)[:, :nprobe].ravel()
        who_all = np.repeat(np.arange(len(queries)), nprobe)
        by_cell = np.argsort(probe, kind="stable")
        probe, who_all = probe[by_cell], who_all[by_cell]
        bounds = np.searchsorted(probe, np.arange(len(self.centres) + 1))
        best = np.full(len(queries), np.inf, np.float32)
        best_id = np.full(len(queries), -1)
        scaled = -2 * queries
        for c in range(len(self.centres)):
            a, b = self.starts[c], self.starts[c + 1]
            who = who_all[bounds[c]:bounds[c + 1]]
            if who.size == 0 or a == b:
                continue
            d = scaled[who] @ self.points[a:b].T + self.sq_norms[a:b][None]
            j = d.argmin(1)
            v = d[np.arange(who.size), j]
            better = v < best[who]
            best[who[better]], best_id[who[better]] = v[better], self.order[a + j[better]]
        return best_id


def main(argv=None):
    import faiss

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--room", default="Coffee_room_01")
    parser.add_argument("--cells", type=int, default=4096)
    parser.add_argument("--nprobe", type=int, nargs="+", default=[64, 128, 192])
    parser.add_argument("--queries", type=int, default=2000)
    parser.add_argument("--hnsw", action="store_true", help="also hnswlib at recall 0.99")
    args = parser.parse_args(argv)
    db = index_data.large_database()
    points = np.ascontiguousarray(db.index.coords_, dtype=np.float32)
    templates = index_data.le2i_queries(args.room, db)
    pick = np.sort(np.random.default_rng(0).permutation(len(templates))[:args.queries])
    queries = np.ascontiguousarray(db.project(templates[pick]), dtype=np.float32)
    truth = faiss_flat(points, faiss).search(queries, 1)[1]
    (centres, cells), seconds = timed(lambda: coarse_cells(points, args.cells))
    print(f"{args.room}: {len(queries)} windows, {len(points)} entries, {args.cells} cells "
          f"(k-means and assignment {seconds:.0f} s)")
    cell_search = CellSearch(points, centres, cells)
    centre_d = cell_search.centre_distances(queries)
    rank = (centre_d < centre_d[np.arange(len(queries)), cells[truth[:, 0]]][:, None]).sum(1)
    print("true nearest entry's cell rank: median {:.0f}, 90th {:.0f}, 99th {:.0f}".format(
        *np.percentile(rank, [50, 90, 99])))
    for nprobe in args.nprobe:
        ids, s = timed(lambda n=nprobe: cell_search.search(queries, n))
        print(f"cells (nprobe {nprobe:4d})      recall {np.mean(ids == truth[:, 0]):.3f}  "
              f"{s / len(queries) * 1e3:.3f} ms/query")
    if args.hnsw:   # at the smallest ef whose recall reaches bench.index's 0.99
        name, build, seconds, recall, _ = hnsw_row(points, queries, truth)
        print(f"{name:<26} recall {recall:.3f}  {seconds * 1e3:.3f} ms/query (built in {build:.0f} s)")


if __name__ == "__main__":
    main()
