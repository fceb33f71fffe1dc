"""Argument checks shared by the core modules.

They turn the numpy errors a caller would otherwise meet deep inside a
computation (broadcasting failures, NaN propagating into a distance) into an
:class:`~.errors.InputError` that names the argument and what was expected.
"""

import numpy as np

from .errors import InputError

__all__ = ["as_float_matrix", "as_float_vector", "as_silhouettes", "check_motion_thresholds",
           "check_positive_int"]


def _as_array(value, name):
    try:
        return np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be array-like, got {type(value).__name__}") from exc


def _check_numeric_finite(arr, name):
    if arr.dtype.kind not in "biuf":
        raise InputError(f"{name} must hold numbers, got dtype {arr.dtype}")
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        raise InputError(f"{name} contains NaN or infinite values")


def as_float_matrix(value, name, n_features=None, min_rows=1):
    """Return ``value`` as a C-contiguous float32 array of shape (n, d).

    Parameters
    ----------
    value : array-like, shape (n, d)
    name : str
        Argument name used in error messages.
    n_features : int, optional
        Required number of columns.
    min_rows : int
        Minimum number of rows.
    """
    arr = _as_array(value, name)
    if arr.ndim != 2:
        raise InputError(f"{name} must be a 2-D array (n_samples, n_features), got shape {arr.shape}")
    if arr.shape[0] < min_rows:
        raise InputError(f"{name} needs at least {min_rows} row(s), got {arr.shape[0]}")
    if arr.shape[1] == 0:
        raise InputError(f"{name} has no columns")
    if n_features is not None and arr.shape[1] != n_features:
        raise InputError(f"{name} has {arr.shape[1]} features, expected {n_features}")
    _check_numeric_finite(arr, name)
    return np.ascontiguousarray(arr, dtype=np.float32)


def as_float_vector(value, name, n_features=None):
    """Return ``value`` as a float32 vector of shape (d,)."""
    arr = _as_array(value, name)
    if arr.ndim != 1 or arr.size == 0:
        raise InputError(f"{name} must be a non-empty 1-D array, got shape {arr.shape}")
    if n_features is not None and arr.shape[0] != n_features:
        raise InputError(f"{name} has {arr.shape[0]} features, expected {n_features}")
    _check_numeric_finite(arr, name)
    return np.ascontiguousarray(arr, dtype=np.float32)


def as_silhouettes(value, name="silhouettes", min_frames=2):
    """Return a silhouette sequence as a bool array of shape (T, H, W).

    Accepts bool or unsigned-integer masks (any non-zero pixel is foreground);
    float input is refused because its meaning (probability? intensity?) is
    ambiguous.
    """
    arr = _as_array(value, name)
    if arr.ndim != 3:
        raise InputError(f"{name} must have shape (frames, height, width), got shape {arr.shape}")
    if arr.dtype != np.bool_ and arr.dtype.kind != "u":
        raise InputError(f"{name} must be bool or uint8 masks, got dtype {arr.dtype}")
    if arr.shape[1] == 0 or arr.shape[2] == 0:
        raise InputError(f"{name} has empty frames of shape {arr.shape[1:]}")
    if arr.shape[0] < min_frames:
        raise InputError(f"{name} needs at least {min_frames} frames, got {arr.shape[0]}")
    return arr.astype(bool, copy=False)


def check_positive_int(value, name, minimum=1):
    """Return ``value`` as int, requiring an integer ≥ ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InputError(f"{name} must be an integer, got {value!r}")
    if value < minimum:
        raise InputError(f"{name} must be >= {minimum}, got {value}")
    return int(value)


def check_motion_thresholds(values):
    """Validated {motion id: positive float} (an empty dict for None)."""
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise InputError(f"motion thresholds must be a mapping of motion to distance, got {values!r}")
    out = {}
    for motion, t in values.items():
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not float(t) > 0:
            raise InputError(f"the threshold of {motion!r} must be a positive distance, got {t!r}")
        out[str(motion)] = float(t)
    return out
