"""Benchmark of the B-tree index against numpy brute force (``make bench-index``).

Data: N points in 100 dimensions with a PCA-like spectrum (standard deviation
of coordinate j ∝ j^-0.75), clustered like a motion database: one cluster per
(motion, view) pair, each a smooth trajectory (consecutive windows of a clip)
plus jitter. Queries are stored points plus noise. Brute force is measured in
the same run, on the same queries, one query at a time, like the index.

Usage: python -m bench.index [--sizes 10000 100000 1000000] [--queries 200]
"""

import argparse
import time

import numpy as np

from eigenmotion.core import BTreeIndex, brute_force_search

DIMS = 100


def clustered_points(n, rng, n_clusters=13 * 36):
    """Motion×view-like data: smooth trajectories around cluster centres, float32 (n, 100)."""
    scale = np.arange(1, DIMS + 1, dtype=np.float64) ** -0.75
    centres = rng.normal(size=(n_clusters, DIMS)) * scale
    drift = rng.normal(size=(n_clusters, 3, DIMS)) * scale * 0.35
    cluster = rng.integers(0, n_clusters, size=n)
    t = rng.uniform(0, 2 * np.pi, size=n)
    path = (np.sin(t)[:, None] * drift[cluster, 0] + np.cos(t)[:, None] * drift[cluster, 1]
            + np.sin(2 * t)[:, None] * drift[cluster, 2])
    jitter = rng.normal(size=(n, DIMS)) * scale * 0.08
    return (centres[cluster] + path + jitter).astype(np.float32)


def percentile_ms(samples, q):
    return float(np.percentile(samples, q) * 1e3)


def time_queries(fn, queries):
    lat = []
    for q in queries:
        t0 = time.perf_counter()
        fn(q[None, :])
        lat.append(time.perf_counter() - t0)
    return np.asarray(lat)


def run(sizes, n_queries, n_brute, seed, noise_level):
    rng = np.random.default_rng(seed)
    rows = []
    for n in sizes:
        points = clustered_points(n, rng)
        picks = rng.choice(n, size=n_queries, replace=False)
        noise = rng.normal(size=(n_queries, DIMS)).astype(np.float32)
        noise *= noise_level * np.arange(1, DIMS + 1, dtype=np.float32) ** -0.75
        queries = points[picks] + noise

        _, truth = brute_force_search(points, queries, k=1)
        brute_lat = time_queries(lambda q, p=points: brute_force_search(p, q, k=1), queries[:n_brute])
        brute_p50 = np.median(brute_lat)
        rows.append((n, "brute force", 0.0, percentile_ms(brute_lat, 50),
                     percentile_ms(brute_lat, 99), 1.0, 1.0))

        t0 = time.perf_counter()
        index = BTreeIndex().fit(points)
        build = time.perf_counter() - t0
        for mode, kwargs in (("exact", {}), ("approximate", {"max_leaves": 16}), ("cell", {})):
            lat = time_queries(lambda q, ix=index, m=mode, kw=kwargs: ix.search(q, k=1, mode=m, **kw),
                               queries)
            _, ids = index.search(queries, k=1, mode=mode, **kwargs)
            recall = float((ids[:, 0] == truth[:, 0]).mean())
            rows.append((n, mode, build, percentile_ms(lat, 50), percentile_ms(lat, 99), recall,
                         brute_p50 / np.median(lat)))
        del index  # free ~1 GB before the next size
    return rows


def print_table(rows):
    head = (f"{'N':>9} {'method':<12} {'build s':>8} {'p50 ms':>9} {'p99 ms':>9} "
            f"{'recall@1':>9} {'speed×':>8}")
    print(head)
    print("-" * len(head))
    for n, mode, build, p50, p99, recall, speed in rows:
        build_s = f"{build:8.2f}" if mode != "brute force" else f"{'-':>8}"
        print(f"{n:>9} {mode:<12} {build_s} {p50:9.3f} {p99:9.3f} {recall:9.3f} {speed:8.1f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[10_000, 100_000, 1_000_000])
    parser.add_argument("--queries", type=int, default=200)
    parser.add_argument("--brute-queries", type=int, default=30,
                        help="queries timed for brute force (it is slow at 1e6)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--noise", type=float, default=0.05,
                        help="query noise relative to each coordinate's scale (jitter is 0.08)")
    args = parser.parse_args(argv)
    print(f"100-D clustered points; queries = stored points + {args.noise} x per-coordinate noise")
    print_table(run(args.sizes, args.queries, args.brute_queries, args.seed, args.noise))


if __name__ == "__main__":
    main()
