"""Eigenspace of motion templates: the Karhunen–Loève transform (claim 5, eqs. 2–9).

Templates are points in a space of ``n_features`` dimensions
(:attr:`~.template.MotionTemplate.n_features`, 9,216 with the defaults); the
KL transform (PCA) finds the few directions along which they vary, so every
template becomes a short vector of eigen-coordinates that can be indexed.
"""

import numpy as np

from ..errors import InputError, NotFittedError
from ..params import IndexParams
from ..validation import as_float_matrix

__all__ = ["Eigenspace"]


def _nonzero_eigh(sym):
    """Eigenpairs of a symmetric PSD matrix, descending, numerically zero ones dropped."""
    evals, vecs = np.linalg.eigh(sym)
    order = np.argsort(evals)[::-1]
    evals, vecs = evals[order], vecs[:, order]
    if evals.size == 0 or evals[0] <= 0:
        return evals[:0], vecs[:, :0]
    keep = evals > evals[0] * 1e-10
    return evals[keep], vecs[:, keep]


class Eigenspace:
    """Mean-centred Karhunen–Loève transform with a scikit-learn interface.

    Parameters
    ----------
    n_components : int or float or None, default :attr:`~..params.IndexParams.n_components`
        Number of eigenvectors to keep. An int keeps that many (at most the
        rank of the data); a float in (0, 1] keeps the fewest whose explained
        variance reaches that fraction; None keeps every non-zero one.

    Attributes
    ----------
    mean_ : ndarray of float32, shape (n_features,)
        Mean template (eq. 2's average image).
    components_ : ndarray of float32, shape (n_components_, n_features)
        Orthonormal eigenvectors, largest eigenvalue first; each row's sign is
        fixed so that its largest-magnitude entry is positive (reproducible).
    explained_variance_ : ndarray of float32, shape (n_components_,)
        Eigenvalues of the sample covariance (divided by n_samples - 1).
    explained_variance_ratio_ : ndarray of float32, shape (n_components_,)
        Eigenvalues as a fraction of the total variance.
    n_components_ : int
    n_features_in_ : int
    n_samples_seen_ : int

    Notes
    -----
    With fewer samples than features (the usual case: hundreds of templates
    of thousands of pixels) the eigenvectors are found from the ``n × n`` Gram matrix
    (the snapshot method) instead of the ``d × d`` covariance; both give the
    same subspace. Arithmetic is float64 inside, float32 at the boundary.
    """

    def __init__(self, n_components=IndexParams.n_components):
        self.n_components = n_components

    def _check_n_components(self):
        k = self.n_components
        if k is None:
            return
        if isinstance(k, bool):
            raise InputError(f"n_components must be an int, a float in (0, 1] or None, got {k!r}")
        if isinstance(k, (int, np.integer)):
            if k < 1:
                raise InputError(f"n_components must be >= 1, got {k}")
        elif isinstance(k, (float, np.floating)):
            if not 0.0 < k <= 1.0:
                raise InputError(f"n_components as a fraction must be in (0, 1], got {k}")
        else:
            raise InputError(f"n_components must be an int, a float in (0, 1] or None, got {k!r}")

    def fit(self, X):
        """Learn the eigenspace of the templates.

        Parameters
        ----------
        X : array-like, shape (n_samples, n_features)
            Template vectors, n_samples >= 2.

        Returns
        -------
        self
        """
        self._check_n_components()
        X = as_float_matrix(X, "X", min_rows=2)
        n, d = X.shape
        Xc = X.astype(np.float64)
        mean = Xc.mean(axis=0)
        Xc -= mean      # in place: one float64 copy of the templates, not two
        # The total scatter a block of rows at a time: no second n×d array.
        total = float(sum(np.einsum("ij,ij->", b, b) for b in np.array_split(Xc, max(1, n // 256))))
        if n < d:
            # Snapshot method: eigenvectors of Xc Xcᵀ (n×n) map to those of XcᵀXc; only the
            # components kept are mapped (d×k, not d×n).
            evals, vecs = _nonzero_eigh(Xc @ Xc.T)
            k = self._resolve_k(evals / total) if evals.size else 0
            comps = ((Xc.T @ vecs[:, :k]) / np.sqrt(evals[:k])).T
        else:
            evals, vecs = _nonzero_eigh(Xc.T @ Xc)
            comps = vecs.T
        return self._set_fitted(mean, evals, comps, total, n, d)

    def fit_rows(self, rows, memory_bytes=None):
        """Learn the eigenspace of :class:`~.template_rows.TemplateRows`, within a memory bound.

        Rows whose float64 copy fits in ``memory_bytes`` (default
        :data:`~.streamed_fit.FIT_IN_MEMORY_BYTES`) are fitted exactly by :meth:`fit`;
        more are fitted by a streamed randomized range finder
        (:func:`~.streamed_fit.streamed_eigenpairs`), a block at a time, so a long
        footage take never needs its templates in memory.

        Returns
        -------
        self
        """
        from .streamed_fit import FIT_IN_MEMORY_BYTES, streamed_eigenpairs

        self._check_n_components()
        budget = FIT_IN_MEMORY_BYTES if memory_bytes is None else memory_bytes
        if len(rows) * rows.n_features * 8 <= budget:
            return self.fit(rows.to_array())
        if len(rows) < 2:
            raise InputError(f"X needs at least 2 rows, got {len(rows)}")
        mean, evals, comps, total = streamed_eigenpairs(rows, self._enough)
        return self._set_fitted(mean, evals, comps, total, len(rows), rows.n_features)

    def _enough(self, evals, total):
        """Whether ``evals`` (the largest, descending) already hold the components kept."""
        k = self.n_components
        if k is None:
            return False
        if isinstance(k, (int, np.integer)):
            return evals.size >= k
        return evals.sum() >= (float(k) - 1e-9) * total

    def _set_fitted(self, mean, evals, comps, total, n, d):
        if evals.size == 0:
            raise InputError("X has no variance: all templates are identical")
        ratio = evals / total
        k = self._resolve_k(ratio)
        comps = comps[:k]
        # Deterministic signs: eigh may return v or -v depending on the LAPACK build.
        signs = np.sign(comps[np.arange(k), np.abs(comps).argmax(axis=1)])
        comps = comps * signs[:, None]

        self.mean_ = np.asarray(mean).astype(np.float32)
        self.components_ = np.ascontiguousarray(comps, dtype=np.float32)
        self.explained_variance_ = (evals[:k] / (n - 1)).astype(np.float32)
        self.explained_variance_ratio_ = ratio[:k].astype(np.float32)
        self.n_components_ = int(k)
        self.n_features_in_ = int(d)
        self.n_samples_seen_ = int(n)
        return self

    def _resolve_k(self, ratio):
        k = self.n_components
        if k is None:
            return ratio.size
        if isinstance(k, (int, np.integer)):
            return int(min(k, ratio.size))
        cum = np.cumsum(ratio)
        return int(min(np.searchsorted(cum, float(k) - 1e-9) + 1, ratio.size))

    def _check_fitted(self):
        if not hasattr(self, "components_"):
            raise NotFittedError("this Eigenspace is not fitted yet: call fit(X) first")

    def transform(self, X):
        """Project templates to eigen-coordinates.

        Parameters
        ----------
        X : array-like, shape (n_samples, n_features) or (n_features,)

        Returns
        -------
        ndarray of float32, shape (n_samples, n_components_) or (n_components_,)
        """
        self._check_fitted()
        single = np.ndim(X) == 1
        X = as_float_matrix(np.atleast_2d(X) if single else X, "X", n_features=self.n_features_in_)
        Y = (X - self.mean_) @ self.components_.T
        return Y[0] if single else Y

    def inverse_transform(self, Y):
        """Map eigen-coordinates back to template space.

        Parameters
        ----------
        Y : array-like, shape (n_samples, n_components_) or (n_components_,)

        Returns
        -------
        ndarray of float32, shape (n_samples, n_features) or (n_features,)
        """
        self._check_fitted()
        single = np.ndim(Y) == 1
        Y = as_float_matrix(np.atleast_2d(Y) if single else Y, "Y", n_features=self.n_components_)
        X = Y @ self.components_ + self.mean_
        return X[0] if single else X

    def fit_transform(self, X):
        """``fit(X)`` then ``transform(X)``."""
        return self.fit(X).transform(X)

    @classmethod
    def from_arrays(cls, mean, components, explained_variance, explained_variance_ratio,
                    n_samples_seen, n_components=None):
        """Rebuild a fitted eigenspace from stored arrays (see :mod:`.database`)."""
        obj = cls(n_components=n_components)
        obj.mean_ = np.ascontiguousarray(mean, dtype=np.float32)
        obj.components_ = np.ascontiguousarray(components, dtype=np.float32)
        obj.explained_variance_ = np.asarray(explained_variance, dtype=np.float32)
        obj.explained_variance_ratio_ = np.asarray(explained_variance_ratio, dtype=np.float32)
        obj.n_components_ = int(obj.components_.shape[0])
        obj.n_features_in_ = int(obj.components_.shape[1])
        obj.n_samples_seen_ = int(n_samples_seen)
        if obj.mean_.shape != (obj.n_features_in_,):
            raise InputError(f"mean has shape {obj.mean_.shape}, expected ({obj.n_features_in_},)")
        return obj

    def __repr__(self):
        return f"Eigenspace(n_components={self.n_components!r})"
