"""Benchmark of the index on real queries (``make bench-index``; issue 18, part 3).

Database: a million entries filmed from the shared mocap library (every BVH take,
1.2 s windows on every frame, 24 ring cameras, three bodies; :mod:`bench.index_corpus`),
in 144 eigen-coordinates; 1e4 and 1e5 are seeded random subsets of its points.
Queries: the templates of the Le2i capture windows of one room projected into its
eigenspace, as capture projects them — they lie far from every entry, not next to one.
In one run, on the same queries, one thread each (``OPENBLAS_NUM_THREADS=1``): numpy
brute force one query at a time and all at once, faiss ``IndexFlatL2``, our exact and
approximate searches (all queries at once, as capture now searches a clip), and
hnswlib at the smallest ``ef`` (our approximate: the fewest k-means cells probed) whose
recall@1 reaches 0.99, both on steps of at most 1.5x. ``speed×`` is against numpy one
query at a time; memory is what the index holds per entry beyond nothing (faiss flat:
the float32 points; ours, approximate: also the cell-ordered copy).

Usage: python -m bench.index [--rooms Coffee_room_01 Home_02] [--sizes ...] [--queries 2000]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from eigenmotion.core import BTreeIndex, brute_force_search
from tools.package_alias import ROOT

from . import index_data

RECALL = 0.99
# hnswlib's ef and our cells probed, tried in turn until recall reaches RECALL: the same
# steps for both, none over 1.5x, so neither is shown far past the recall it needs.
SETTINGS = (8, 12, 16, 24, 32, 48, 64, 96, 128, 160, 192, 224, 256, 320, 384, 512, 768, 1024,
            1536, 2048)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def _recall(ids, truth):
    return float((ids[:, 0] == truth[:, 0]).mean())


def numpy_rows(points, queries, n_single, k):
    single = [timed(lambda q=q: brute_force_search(points, q[None], k=k))[1]
              for q in queries[:n_single]]
    (_, truth), batched = timed(lambda: brute_force_search(points, queries, k=k))
    per_query = float(np.mean(single))
    return truth, per_query, [("numpy, one query at a time", 0.0, per_query, 1.0, points.shape[1] * 4),
                              ("numpy, all queries at once", 0.0, batched / len(queries), 1.0,
                               points.shape[1] * 4)]


def faiss_row(points, queries, truth, k):
    import faiss

    faiss.omp_set_num_threads(1)
    index, build = timed(lambda: faiss_flat(points, faiss))
    (_, ids), seconds = timed(lambda: index.search(queries, k))
    return ("faiss IndexFlatL2", build, seconds / len(queries), _recall(ids, truth), points.shape[1] * 4)


def faiss_flat(points, faiss):
    index = faiss.IndexFlatL2(points.shape[1])
    index.add(points)
    return index


def our_rows(points, queries, truth, k):
    index, build = timed(lambda: _fitted(points))
    per_entry = (index.coords_.nbytes + index.ids_.nbytes + index.keys_.nbytes
                 + index.block_search().nbytes) / len(points)
    (_, ids), seconds = timed(lambda: index.search(queries, k=k))
    rows = [("ours, exact", build, seconds / len(queries), _recall(ids, truth), per_entry)]
    if k == 1:
        cells = index.codebook_.n_cells_
        per_entry += (index.cells_.nbytes + index.cell_search().nbytes) / len(points)
        for n_probe in [n for n in SETTINGS if n < cells] + [cells]:
            (_, ids), seconds = timed(lambda p=n_probe: index.search(
                queries, mode="approximate", n_probe=p))
            if _recall(ids, truth) >= RECALL or n_probe == cells:
                rows.append((f"ours, approx. ({n_probe}/{cells} cells)", build,
                             seconds / len(queries), _recall(ids, truth), per_entry))
                break
    return rows


def _fitted(points):
    index = BTreeIndex().fit(points)    # with the k-means cells of approximate search
    index.block_search()    # the exact search's bounds and the cell-ordered copy are
    index.cell_search()     # part of the build
    return index


def hnsw_row(points, queries, truth):
    import hnswlib

    def build():
        index = hnswlib.Index(space="l2", dim=points.shape[1])
        index.init_index(max_elements=len(points), M=16, ef_construction=200, random_seed=0)
        index.add_items(points, num_threads=os.cpu_count())
        return index

    index, build_s = timed(build)
    index.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        index.save_index(os.path.join(tmp, "hnsw.bin"))
        per_entry = os.path.getsize(os.path.join(tmp, "hnsw.bin")) / len(points)
    for ef in SETTINGS:
        index.set_ef(ef)
        (ids, _), seconds = timed(lambda: index.knn_query(queries, k=1, num_threads=1))
        if _recall(ids, truth) >= RECALL or ef == SETTINGS[-1]:
            return (f"hnswlib (M 16, ef {ef})", build_s, seconds / len(queries),
                    _recall(ids, truth), per_entry)


def run(points_all, queries, sizes, n_single, seed):
    rng = np.random.default_rng(seed)
    table = []
    for n in sizes:
        points = points_all if n >= len(points_all) else points_all[np.sort(
            rng.choice(len(points_all), n, replace=False))]
        points = np.ascontiguousarray(points)
        for k in (1, 32):
            truth, single, rows = numpy_rows(points, queries, n_single, k)
            rows.append(faiss_row(points, queries, truth, k))
            rows += our_rows(points, queries, truth, k)
            if k == 1:
                rows.append(hnsw_row(points, queries, truth))
            table += [(len(points), k, *row, single / row[2]) for row in rows]
    return table


def residual(points, queries):
    """Median nearest-entry distance of the queries, in per-coordinate standard deviations
    of the entries (the issue's measure: ~1.3 on the default database)."""
    d, _ = brute_force_search(points, queries, k=1)
    spread = np.sqrt(points.var(axis=0).mean())
    return float(np.median(d[:, 0]) / np.sqrt(points.shape[1]) / spread)


def print_table(rows):
    head = (f"{'N':>8} {'k':>3} {'method':<32} {'build s':>8} {'ms/query':>9} {'recall@1':>9} "
            f"{'B/entry':>8} {'speed×':>7}")
    print(head)
    print("-" * len(head))
    for n, k, method, build, seconds, recall, per_entry, speed in rows:
        print(f"{n:>8} {k:>3} {method:<32} {build:8.2f} {seconds * 1e3:9.3f} {recall:9.3f} "
              f"{per_entry:8.0f} {speed:7.1f}")


def open_rows(db_path, video):
    """Wall seconds of ``eigenmotion info`` and of a capture of one Le2i video, as a user
    runs them (a fresh process each, imports included), on the default and the large
    database."""
    out = []
    for name, path in (("default database", index_data.DEFAULT_DB), ("1e6 database", db_path)):
        with tempfile.TemporaryDirectory() as tmp:
            for what, args in (("info", ["info", str(path)]),
                               ("capture", ["capture", str(video), "--db", str(path), "--json",
                                            os.path.join(tmp, "c.json"), "--quiet"])):
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "tools.launch", *args], cwd=ROOT, check=True,
                               stdout=subprocess.DEVNULL)
                out.append((name, what, time.perf_counter() - t0))
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rooms", nargs="+", default=["Coffee_room_01", "Home_02"])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--queries", type=int, default=2000, help="Le2i windows per room")
    parser.add_argument("--single", type=int, default=50,
                        help="queries timed one at a time for numpy (slow at 1e6)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    db = index_data.large_database()
    points = db.index.coords_
    for room in args.rooms:
        templates = index_data.le2i_queries(room, db)
        pick = np.random.default_rng(args.seed).permutation(len(templates))[:args.queries]
        queries = np.ascontiguousarray(db.project(templates[np.sort(pick)]), dtype=np.float32)
        print(f"\n{room}: {len(queries)} of its {len(templates)} capture windows as queries; "
              f"database {len(points)} entries x {points.shape[1]} coordinates; query residual "
              f"{residual(points, queries[:200]):.2f} coordinate sd")
        print_table(run(points, queries, args.sizes, args.single, args.seed))
    video = sorted((index_data.LE2I / args.rooms[0] / "Videos").glob("*"))[0]
    print(f"\nOpening a database, as a user runs it (fresh process; capture of {video.name}, "
          f"{args.rooms[0]})")
    print(f"{'database':<18} {'command':<8} {'wall s':>7}")
    for name, what, seconds in open_rows(db.path, video):
        print(f"{name:<18} {what:<8} {seconds:7.2f}")


if __name__ == "__main__":
    main()
