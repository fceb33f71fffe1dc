import numpy as np
import pytest

from eigenmotion.core import Eigenspace, InputError, NotFittedError


def low_rank(rng, n=60, d=200, rank=12):
    basis = np.linalg.qr(rng.normal(size=(d, rank)))[0].T
    weights = rng.normal(size=(n, rank)) * (0.7 ** np.arange(rank))
    return (weights @ basis + rng.normal(size=d)).astype(np.float32)


def test_matches_numpy_svd_and_is_orthonormal(rng):
    X = low_rank(rng)
    es = Eigenspace(n_components=5).fit(X)
    assert es.components_.dtype == np.float32 and es.components_.shape == (5, 200)
    np.testing.assert_allclose(es.components_ @ es.components_.T, np.eye(5), atol=1e-5)
    Xc = X.astype(np.float64) - X.mean(0)
    _, s, vt = np.linalg.svd(Xc, full_matrices=False)
    np.testing.assert_allclose(es.explained_variance_, s[:5] ** 2 / (len(X) - 1), rtol=1e-4)
    np.testing.assert_allclose(np.abs(es.components_ @ vt[:5].T), np.eye(5), atol=1e-4)
    np.testing.assert_allclose(es.mean_, X.mean(0), atol=1e-5)


def test_gram_and_covariance_paths_agree(rng):
    X = low_rank(rng, n=40, d=30, rank=8)   # n > d: covariance path
    wide = np.concatenate([X, np.zeros((40, 50), np.float32)], axis=1)  # n < d: snapshot path
    a = Eigenspace(n_components=6).fit(X)
    b = Eigenspace(n_components=6).fit(wide)
    np.testing.assert_allclose(a.explained_variance_, b.explained_variance_, rtol=1e-4)
    np.testing.assert_allclose(a.components_, b.components_[:, :30], atol=1e-4)
    np.testing.assert_allclose(a.transform(X), b.transform(wide), atol=1e-4)


def test_reconstruction_error_falls_with_k(rng):
    X = low_rank(rng)
    errors = []
    for k in (1, 2, 4, 8, 12):
        es = Eigenspace(n_components=k).fit(X)
        errors.append(float(np.linalg.norm(es.inverse_transform(es.transform(X)) - X)))
    assert all(a > b for a, b in zip(errors, errors[1:]))
    assert errors[-1] < 1e-3 * errors[0]


def test_fraction_of_variance_selects_k(rng):
    X = low_rank(rng)
    es = Eigenspace(n_components=0.9).fit(X)
    ratios = np.cumsum(es.explained_variance_ratio_)
    assert ratios[-1] >= 0.9 - 1e-6
    assert es.n_components_ == 1 or ratios[-2] < 0.9
    full = Eigenspace(n_components=None).fit(X)
    assert full.n_components_ == 12
    assert float(full.explained_variance_ratio_.sum()) == pytest.approx(1.0, abs=1e-4)


def test_single_vector_and_float32_io(rng):
    X = low_rank(rng)
    es = Eigenspace(n_components=3).fit(X.astype(np.float64))
    y = es.transform(X[0])
    assert y.shape == (3,) and y.dtype == np.float32
    assert es.inverse_transform(y).shape == (200,)
    np.testing.assert_allclose(es.fit_transform(X)[0], y, atol=1e-5)


def test_deterministic_signs(rng):
    X = low_rank(rng)
    a = Eigenspace(4).fit(X).components_
    b = Eigenspace(4).fit(X[::-1].copy()).components_
    np.testing.assert_allclose(a, b, atol=1e-4)


@pytest.mark.parametrize("X, message", [
    (np.zeros((1, 5)), "X needs at least 2 row"),
    (np.zeros(5), "X must be a 2-D array"),
    (np.ones((4, 5)), "X has no variance"),
    (np.array([[0.0, np.nan], [1.0, 2.0]]), "X contains NaN"),
    (np.array([["a", "b"], ["c", "d"]]), "X must hold numbers"),
    (np.zeros((3, 0)), "X has no columns"),
])
def test_bad_fit_input(X, message):
    with pytest.raises(InputError, match=message):
        Eigenspace(2).fit(X)


@pytest.mark.parametrize("k, message", [
    (0, "n_components must be >= 1"), (1.5, r"must be in \(0, 1\]"), ("all", "must be an int"),
    (True, "must be an int"),
])
def test_bad_n_components(rng, k, message):
    with pytest.raises(InputError, match=message):
        Eigenspace(k).fit(low_rank(rng))


def test_not_fitted_and_wrong_width(rng):
    with pytest.raises(NotFittedError, match="not fitted yet"):
        Eigenspace().transform(np.zeros((2, 3)))
    es = Eigenspace(2).fit(low_rank(rng))
    with pytest.raises(InputError, match="X has 10 features, expected 200"):
        es.transform(np.zeros((2, 10)))
    with pytest.raises(InputError, match="Y has 3 features, expected 2"):
        es.inverse_transform(np.zeros((2, 3)))
