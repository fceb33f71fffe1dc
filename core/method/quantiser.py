"""Quantisation of eigen-coordinates into B-tree keys (eq. 10).

Each of the first ``n_digits`` eigen-coordinates is cut into ``n_sections``
sections of width ``L``; the section numbers are the digits of a base-R key.
The most significant digit is the first (largest-variance) coordinate, so all
points sharing a prefix of digits occupy one contiguous range of keys: this is
what lets a B-tree answer "every point in this cell or group of cells" with a
single range scan.

The outermost sections are open-ended (they extend to ±infinity), so every
point — also a query far outside the training data — has a valid key.
"""

import numpy as np

from ..errors import InputError, NotFittedError
from ..validation import as_float_matrix, check_positive_int

__all__ = ["Quantiser"]


class Quantiser:
    """Map eigen-coordinates to K-digit base-R integer keys.

    Parameters
    ----------
    n_digits : int, default 8
        K, the number of leading coordinates that form the key.
    n_sections : int, default 8
        R, the number of sections per coordinate.
    section_width : float or array-like of shape (n_digits,) or None
        L, the width of a section. None derives it per coordinate from the
        data: the central ``1 - 2 * tail`` of the values is split into R equal
        sections.
    tail : float, default 0.005
        Fraction of points allowed beyond each end when ``section_width`` is None.

    Attributes
    ----------
    origin_ : ndarray of float64, shape (n_digits_,)
        Lower edge of section 1 minus one width (i.e. where section 0 would start).
    width_ : ndarray of float64, shape (n_digits_,)
    n_digits_ : int
        K actually used: at most the number of coordinates.
    """

    def __init__(self, n_digits=8, n_sections=8, section_width=None, tail=0.005):
        self.n_digits = n_digits
        self.n_sections = n_sections
        self.section_width = section_width
        self.tail = tail

    def fit(self, Y):
        """Choose section edges for coordinates ``Y`` of shape (n, d)."""
        k = check_positive_int(self.n_digits, "n_digits")
        r = check_positive_int(self.n_sections, "n_sections", minimum=2)
        if k * np.log2(r) >= 62:
            raise InputError(f"n_sections ** n_digits = {r}**{k} does not fit a 64-bit key")
        if not 0.0 <= float(self.tail) < 0.5:
            raise InputError(f"tail must be in [0, 0.5), got {self.tail}")
        Y = as_float_matrix(Y, "Y")
        k = min(k, Y.shape[1])
        lead = Y[:, :k].astype(np.float64)
        if self.section_width is None:
            lo = np.quantile(lead, self.tail, axis=0)
            hi = np.quantile(lead, 1.0 - self.tail, axis=0)
            span = hi - lo
            # A coordinate with no spread still needs a positive width.
            span = np.where(span > 0, span, np.maximum(np.abs(lo), 1.0) * 1e-6)
            width = span / r
            origin = (lo + hi) / 2.0 - width * r / 2.0
        else:
            width = np.broadcast_to(np.asarray(self.section_width, dtype=np.float64), (k,)).copy()
            if not (np.isfinite(width).all() and (width > 0).all()):
                raise InputError(f"section_width must be positive and finite, got {self.section_width}")
            origin = np.median(lead, axis=0) - width * r / 2.0
        return self._set(origin, width, r)

    def _set(self, origin, width, n_sections):
        self.origin_ = np.asarray(origin, dtype=np.float64)
        self.width_ = np.asarray(width, dtype=np.float64)
        self.n_digits_ = int(self.origin_.size)
        self.n_sections_ = int(n_sections)
        self.place_values_ = self.n_sections_ ** np.arange(self.n_digits_ - 1, -1, -1, dtype=np.int64)
        return self

    @classmethod
    def from_arrays(cls, origin, width, n_sections):
        """Rebuild a fitted quantiser from stored arrays."""
        origin = np.asarray(origin, dtype=np.float64).reshape(-1)
        width = np.asarray(width, dtype=np.float64).reshape(-1)
        if origin.shape != width.shape or not (width > 0).all():
            raise InputError("quantiser origin and width must be equal-length, with positive widths")
        obj = cls(n_digits=int(origin.size), n_sections=int(n_sections))
        return obj._set(origin, width, int(n_sections))

    def _check_fitted(self):
        if not hasattr(self, "origin_"):
            raise NotFittedError("this Quantiser is not fitted yet: call fit(Y) first")

    def digits(self, Y):
        """Section number of each leading coordinate, int64 array of shape (n, n_digits_)."""
        self._check_fitted()
        lead = np.asarray(Y)[:, :self.n_digits_].astype(np.float64)   # not all of Y: 1e6 × d
        raw = np.floor((lead - self.origin_) / self.width_)
        return np.clip(raw, 0, self.n_sections_ - 1).astype(np.int64)

    def keys(self, Y):
        """B-tree keys, int64 array of shape (n,)."""
        return self.digits(Y) @ self.place_values_
