import numpy as np
import pytest

from eigenmotion.core import BTreeIndex, InputError, NotFittedError, Quantiser, brute_force_search


def exact_oracle(points, queries, k):
    """Float64 brute force, independent of brute_force_search's shortcut."""
    d = ((queries[:, None, :].astype(np.float64) - points[None, :, :]) ** 2).sum(-1)
    order = np.argsort(d, axis=1, kind="stable")[:, :k]
    return np.sqrt(np.take_along_axis(d, order, 1)), order


def pca_like(rng, n, d):
    return (rng.normal(size=(n, d)) * np.arange(1, d + 1) ** -0.8).astype(np.float32)


def clustered(rng, n, d, n_clusters=12):
    centres = rng.normal(size=(n_clusters, d)) * 3
    labels = rng.integers(0, n_clusters, size=n)
    return (centres[labels] + rng.normal(size=(n, d)) * 0.3).astype(np.float32)


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("make", [pca_like, clustered])
@pytest.mark.parametrize("k", [1, 5])
@pytest.mark.parametrize("n_head", [1, 4, 100], ids=["head1", "head4", "all-head"])
def test_exact_search_equals_brute_force(seed, make, k, n_head):
    rng = np.random.default_rng(seed)
    n, d = int(rng.integers(50, 1500)), int(rng.integers(2, 24))
    points = make(rng, n, d)
    queries = np.concatenate([
        points[rng.choice(n, 20)] + rng.normal(size=(20, d)).astype(np.float32) * 0.05,
        make(rng, 20, d) * 1.5,                         # fresh points, some far outside
    ])
    index = BTreeIndex(n_digits=int(rng.integers(1, 9)), n_sections=int(rng.integers(2, 9)),
                       leaf_size=int(rng.integers(1, 300)), n_head=n_head).fit(points)
    dist, ids = index.search(queries, k=k)
    want_d, want_i = exact_oracle(points, queries, k)
    assert dist.dtype == np.float32 and ids.dtype == np.int64 and ids.shape == (40, k)
    assert_same_neighbours(dist, ids, want_d, want_i)


def assert_same_neighbours(dist, ids, want_d, want_i):
    np.testing.assert_allclose(dist, want_d, rtol=1e-5, atol=1e-6)
    # Ids must agree except where two neighbours are tied within rounding.
    gaps = np.diff(np.concatenate([want_d, want_d[:, -1:] + 1], axis=1), axis=1)
    untied = gaps > 1e-5
    assert (ids[untied] == want_i[untied]).all()


def test_exact_search_of_more_queries_than_one_batch_equals_brute_force(rng):
    # Queries are worked a batch at a time and their block bounds a few at a time: the
    # answer of every query, across those seams, is brute force's.
    from eigenmotion.core.method import block_search

    points = pca_like(rng, 3000, 10)
    n_queries = block_search._QUERY_BATCH + block_search._BOUND_ROWS + 3
    queries = pca_like(rng, n_queries, 10) * 2.0
    for k in (1, 7):
        dist, ids = BTreeIndex(leaf_size=128).fit(points).search(queries, k=k)
        assert_same_neighbours(dist, ids, *exact_oracle(points, queries, k))


def test_brute_force_helper_matches_oracle(rng):
    points, queries = pca_like(rng, 700, 16), pca_like(rng, 30, 16)
    d, i = brute_force_search(points, queries, k=3)
    want_d, want_i = exact_oracle(points, queries, 3)
    np.testing.assert_allclose(d, want_d, rtol=1e-5)
    assert (i == want_i).all()


def test_custom_ids_and_padding_when_k_exceeds_n(rng):
    points = pca_like(rng, 5, 3)
    index = BTreeIndex().fit(points, ids=[10, 20, 30, 40, 50])
    dist, ids = index.search(points[2], k=8)
    assert ids[0, 0] == 30 and dist[0, 0] == 0.0
    assert (ids[0, 5:] == -1).all() and np.isinf(dist[0, 5:]).all()
    assert sorted(ids[0, :5].tolist()) == [10, 20, 30, 40, 50]


def test_approximate_mode_high_recall_and_cell_mode_misses(rng):
    points = pca_like(rng, 20000, 12)
    queries = points[rng.choice(20000, 200)] + pca_like(rng, 200, 12) * 0.1
    index = BTreeIndex(leaf_size=64).fit(points)
    _, truth = exact_oracle(points, queries, 1)
    _, approx = index.search(queries, mode="approximate", n_probe=8)
    _, cell = index.search(queries, mode="cell")
    exact_recall = (index.search(queries)[1][:, 0] == truth[:, 0]).mean()
    assert exact_recall == 1.0
    assert (approx[:, 0] == truth[:, 0]).mean() >= 0.9
    # An unlimited probe budget is the exact search.
    _, unlimited = index.search(queries, mode="approximate", n_probe=10**9)
    assert (unlimited[:, 0] == truth[:, 0]).all()
    # The patent's single-cell lookup misses neighbours across section boundaries.
    assert (cell[:, 0] == truth[:, 0]).mean() < 0.9


def test_far_queries_and_duplicate_points_are_exact(rng):
    # Real footage windows lie as far from every entry as entries lie from the centre;
    # duplicated points (a still pose filmed twice) tie exactly.
    points = np.concatenate([pca_like(rng, 3000, 20)] * 2)
    queries = pca_like(rng, 300, 20) * 3.0
    dist, ids = BTreeIndex(leaf_size=50).fit(points).search(queries, k=4)
    want_d, _ = exact_oracle(points, queries, 4)
    np.testing.assert_allclose(dist, want_d, rtol=1e-5, atol=1e-6)
    assert (ids[:, 0] % 3000 == ids[:, 1] % 3000).all()   # each nearest point and its copy


def test_points_live_in_an_sqlite_btree(tmp_path, rng):
    points = pca_like(rng, 300, 6)
    index = BTreeIndex(n_digits=4, n_sections=5, leaf_size=32,
                       path=str(tmp_path / "idx.sqlite")).fit(points)
    conn = index.connection_
    # The patent's lookup finds the leaves that hold a key through the B-tree over their spans.
    plan = " ".join(r[-1] for r in conn.execute(
        "EXPLAIN QUERY PLAN SELECT ids FROM points WHERE first_key <= ?1 AND last_key >= ?1", (7,)))
    assert "USING" in plan and "INDEX points_key" in plan
    leaves = conn.execute("SELECT ids, keys FROM points ORDER BY block").fetchall()
    assert len(leaves) == 10    # 300 points, 32 a leaf
    ids = np.concatenate([np.frombuffer(i, "<i8") for i, _ in leaves])
    keys = np.concatenate([np.frombuffer(k, "<i8") for _, k in leaves])
    np.testing.assert_array_equal(keys, index.quantiser_.keys(points)[ids])
    assert (np.diff(keys) >= 0).all() and np.array_equal(np.sort(ids), np.arange(300))
    # Each point's own cell holds it, and only points of that key.
    for q in points[:40]:
        _, found = index.search(q, k=300, mode="cell")
        found = found[0][found[0] >= 0]
        want = np.flatnonzero(index.quantiser_.keys(points) == index.quantiser_.keys(q[None])[0])
        np.testing.assert_array_equal(np.sort(found), want)
    with pytest.raises(InputError, match="already exists; choose a new path"):
        BTreeIndex(path=str(tmp_path / "idx.sqlite")).fit(points)


def test_quantiser_keys_and_digits(rng):
    Y = pca_like(rng, 500, 5)
    q = Quantiser(n_digits=3, n_sections=4).fit(Y)
    digits = q.digits(Y)
    assert digits.min() == 0 and digits.max() == 3 and digits.shape == (500, 3)
    np.testing.assert_array_equal(q.keys(Y), digits[:, 0] * 16 + digits[:, 1] * 4 + digits[:, 2])
    # Far-away values land in the open-ended outer sections.
    assert q.digits(np.full((1, 5), 1e6)).tolist() == [[3, 3, 3]]
    fixed = Quantiser(n_digits=2, n_sections=4, section_width=0.5).fit(Y)
    np.testing.assert_allclose(fixed.width_, [0.5, 0.5])


@pytest.mark.parametrize("kwargs, message", [
    ({"n_sections": 1}, "n_sections must be >= 2"),
    ({"n_digits": 0}, "n_digits must be >= 1"),
    ({"n_digits": 40, "n_sections": 8}, "does not fit a 64-bit key"),
    ({"section_width": -1.0}, "section_width must be positive"),
    ({"leaf_size": 0}, "leaf_size must be >= 1"),
])
def test_bad_index_parameters(rng, kwargs, message):
    with pytest.raises(InputError, match=message):
        BTreeIndex(**kwargs).fit(pca_like(rng, 50, 4))


def test_bad_search_input(rng):
    with pytest.raises(NotFittedError, match="call fit"):
        BTreeIndex().search(np.zeros(3))
    index = BTreeIndex().fit(pca_like(rng, 50, 4))
    with pytest.raises(InputError, match="queries has 3 features, expected 4"):
        index.search(np.zeros(3))
    with pytest.raises(InputError, match="queries contains NaN"):
        index.search(np.array([0.0, np.nan, 0, 0]))
    with pytest.raises(InputError, match="mode must be one of"):
        index.search(np.zeros(4), mode="fast")
    with pytest.raises(InputError, match="k must be >= 1"):
        index.search(np.zeros(4), k=0)
    with pytest.raises(InputError, match="Y needs at least 1 row"):
        BTreeIndex().fit(np.zeros((0, 4)))
    with pytest.raises(InputError, match="ids must be 3 unique integers"):
        BTreeIndex().fit(np.zeros((3, 4)), ids=[1, 1, 2])


def test_a_leaf_size_past_what_sqlite_stores_is_written_in_smaller_leaves(tmp_path, rng, monkeypatch):
    from eigenmotion.core.method import point_leaves

    monkeypatch.setattr(point_leaves, "_LEAF_BYTES", 6 * (16 + 4 * 6))   # six points a leaf
    points = pca_like(rng, 100, 6)
    index = BTreeIndex(n_digits=4, n_sections=5, leaf_size=10 ** 9,
                       path=str(tmp_path / "idx.sqlite")).fit(points)
    sizes = [len(r[0]) // 8 for r in index.connection_.execute("SELECT ids FROM points")]
    assert max(sizes) == 6 and sum(sizes) == 100
    d, i = index.search(points[:5], k=1)
    np.testing.assert_array_equal(i[:, 0], np.arange(5))
