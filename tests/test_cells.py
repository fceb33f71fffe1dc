"""The k-means cells of approximate search, and the search over them, against oracles."""

import numpy as np
import pytest
from test_index import clustered, exact_oracle, pca_like

from eigenmotion.core import BTreeIndex, InputError, NotFittedError
from eigenmotion.core.method.cell_search import CellSearch
from eigenmotion.core.method.cells import CellCodebook, auto_cells
from eigenmotion.core.method.index import default_probes


def blobs(rng, n_blobs=6, per_blob=200, d=5):
    """Points around far-apart centres: (points, true centres, blob of each point)."""
    centres = rng.normal(size=(n_blobs, d)) * 50
    labels = np.repeat(np.arange(n_blobs), per_blob)
    return (centres[labels] + rng.normal(size=(len(labels), d))).astype(np.float32), centres, labels


def test_cells_of_separate_blobs_are_the_blobs(rng):
    points, centres, labels = blobs(rng)
    book = CellCodebook(n_cells=6, points_per_cell=10 ** 6).fit(points)
    cells = book.assign(points)
    # Each cell is one blob (a relabelling), and its centre that blob's mean.
    pairs = set(zip(cells.tolist(), labels.tolist()))
    assert len(pairs) == 6 and len({c for c, _ in pairs}) == 6
    for cell, blob in pairs:
        np.testing.assert_allclose(book.centres_[cell], points[labels == blob].mean(0), atol=1e-4)
        assert np.linalg.norm(book.centres_[cell] - centres[blob]) < 0.5


def test_assignment_is_the_nearest_centre(rng):
    points = pca_like(rng, 3000, 9)
    book = CellCodebook(n_cells=40).fit(points)
    d = ((points[:, None, :].astype(np.float64) - book.centres_[None]) ** 2).sum(-1)
    cells = book.assign(points)
    assert cells.dtype == np.int32
    chosen = d[np.arange(len(points)), cells]
    assert (chosen <= d.min(1) * (1 + 1e-5) + 1e-6).all()


def test_the_fit_is_deterministic_and_seeded(rng):
    points = pca_like(rng, 5000, 7)
    a = CellCodebook(n_cells=30).fit(points).centres_
    np.testing.assert_array_equal(a, CellCodebook(n_cells=30).fit(points.copy()).centres_)
    assert not np.array_equal(a, CellCodebook(n_cells=30, seed=1).fit(points).centres_)


def test_duplicate_points_leave_no_cell_broken():
    # 40 cells over 50 points of which 45 are one point: initial centres repeat, cells
    # empty out, and each empty cell takes a point its centre serves worst.
    points = np.zeros((50, 3), np.float32)
    points[45:] = np.arange(15, dtype=np.float32).reshape(5, 3) + 10
    book = CellCodebook(n_cells=40).fit(points)
    assert book.n_cells_ == 40 and np.isfinite(book.centres_).all()
    cells = book.assign(points)
    for p in range(45, 50):   # every distinct point ends up with a cell of its own
        assert np.allclose(book.centres_[cells[p]], points[p])


def test_an_index_counts_its_cells_once_it_has_points(rng):
    index = BTreeIndex(n_cells=7)
    assert index.stored_cell_count() is None
    assert index.fit(pca_like(rng, 300, 4)).stored_cell_count() == 7


def test_default_cells_and_probes():
    assert [auto_cells(n) for n in (1, 100, 1000, 10 ** 6, 10 ** 9)] == [1, 1, 4, 3906, 65536]
    assert [default_probes(c) for c in (1, 4, 100, 3906)] == [1, 4, 8, 123]
    # Never more cells than points.
    assert CellCodebook(n_cells=10).fit(np.eye(3, dtype=np.float32)).n_cells_ == 3


def test_bad_codebook_input():
    with pytest.raises(InputError, match="n_cells must be >= 1, got 0"):
        CellCodebook(n_cells=0).fit(np.eye(3))
    with pytest.raises(NotFittedError, match="this CellCodebook is not fitted yet"):
        CellCodebook().assign(np.eye(3))
    book = CellCodebook().fit(np.eye(3))
    with pytest.raises(InputError, match=r"Y must have shape \(n, 3\), got \(2, 4\)"):
        book.assign(np.zeros((2, 4)))


@pytest.mark.parametrize("k", [1, 3, 40])
@pytest.mark.parametrize("seed", range(3))
def test_probing_every_cell_is_the_exact_answer(seed, k):
    rng = np.random.default_rng(seed)
    points = clustered(rng, 1500, 10)
    queries = np.concatenate([points[:30] + 0.01, clustered(rng, 30, 10) * 2])
    book = CellCodebook(n_cells=25).fit(points)
    search = CellSearch(points, book.assign(points), book.centres_)
    sq, rows = search.search(queries, k, n_probe=25)
    truth_d, truth = exact_oracle(points, queries, k)
    np.testing.assert_array_equal(rows, truth)
    np.testing.assert_allclose(np.sqrt(sq), truth_d, rtol=1e-6)


def test_fewer_points_in_the_probed_cells_than_k_are_padded(rng):
    points = pca_like(rng, 60, 4)
    book = CellCodebook(n_cells=6).fit(points)
    search = CellSearch(points, book.assign(points), book.centres_)
    sq, rows = search.search(points[:5], k=100, n_probe=1)
    held = np.bincount(book.assign(points), minlength=6)[book.assign(points[:5])]
    assert ((rows >= 0).sum(1) == held).all() and ((rows < 0) == np.isinf(sq)).all()


def test_approximate_recall_on_real_like_queries(rng):
    # Queries about as far from their nearest point as points are from the centre,
    # as real footage windows lie: the default probes find most nearest points.
    points = pca_like(rng, 40000, 16)
    queries = pca_like(rng, 300, 16)
    index = BTreeIndex().fit(points)
    assert index.codebook_.n_cells_ == auto_cells(40000)
    _, truth = exact_oracle(points, queries, 1)
    _, approx = index.search(queries, mode="approximate")
    assert (approx[:, 0] == truth[:, 0]).mean() >= 0.95
