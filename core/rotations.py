"""Rotation math, in one place (3×3 matrices, quaternions as w, x, y, z), vectorised over frames.

Everything that turns, composes or converts rotations — the library's poses,
BVH retargeting, keying onto a rig, time warping — uses these helpers.
"""

import numpy as np

__all__ = ["axis_rotation", "rotation_about", "yaw_rotation", "matrix_to_quaternion", "quaternion_to_matrix",
           "continuous_sign", "local_quaternions", "unit", "rotation_between", "rotation_power",
           "orthonormal"]

_AXES = {"x": 0, "y": 1, "z": 2}


def axis_rotation(axis, degrees):
    """Rotation matrices about a coordinate axis.

    Parameters
    ----------
    axis : {"x", "y", "z"}
    degrees : float or ndarray of shape (T,)

    Returns
    -------
    ndarray of float64, shape (3, 3) or (T, 3, 3)
        Right-handed: a positive angle turns the next axis towards the one after.
    """
    return rotation_about(axis, np.radians(np.asarray(degrees, dtype=np.float64)))


def yaw_rotation(radians):
    """Rotation about the vertical (z) axis by ``radians``, shape (3, 3) or (T, 3, 3)."""
    return rotation_about("z", radians)


def rotation_about(axis, radians):
    """:func:`axis_rotation` with the angle in radians."""
    a = np.asarray(radians, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    i = _AXES[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    m = np.zeros(a.shape + (3, 3))
    m[..., i, i] = 1.0
    m[..., j, j] = c
    m[..., k, k] = c
    m[..., j, k] = -s
    m[..., k, j] = s
    return m


def matrix_to_quaternion(m):
    """Unit quaternions (w, x, y, z) of rotation matrices (..., 3, 3), w >= 0."""
    m = np.asarray(m, dtype=np.float64)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    cands = np.stack([
        np.stack([1 + tr, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                  m[..., 1, 0] - m[..., 0, 1]], -1),
        np.stack([m[..., 2, 1] - m[..., 1, 2], 1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                  m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]], -1),
        np.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0],
                  1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2], m[..., 1, 2] + m[..., 2, 1]], -1),
        np.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0],
                  m[..., 1, 2] + m[..., 2, 1], 1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2]], -1),
    ], axis=-2)
    # Take the numerically largest candidate (Shepperd's method).
    diag = np.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    best = np.argmax(diag, axis=-1)
    q = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quaternion_to_matrix(q):
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) given as (w, x, y, z)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def continuous_sign(q):
    """Flip quaternions (T, ..., 4) in place so that each is on the side of the one before.

    ``q`` and ``-q`` are the same rotation; keys that jump between the two make
    Blender interpolate the long way round. Returns ``q``.
    """
    for t in range(1, q.shape[0]):
        flip = np.einsum("...i,...i->...", q[t], q[t - 1]) < 0
        q[t][flip] *= -1
    return q


def local_quaternions(world, parent, rest):
    """Pose-bone quaternions (T, 4) of one bone, continuous in sign.

    For a bone with rest orientation R (armature space), world rotation W and
    parent world rotation P (None for a root): L = Rᵀ · Pᵀ · W · R.

    Parameters
    ----------
    world, parent : ndarray of float, shape (T, 3, 3)
    rest : ndarray of float, shape (3, 3)
        Orthonormal.
    """
    rel = world if parent is None else np.swapaxes(parent, 1, 2) @ world
    return continuous_sign(matrix_to_quaternion(rest.T @ rel @ rest))


def unit(v):
    """Vectors (..., 3) scaled to unit length (zero vectors stay zero)."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 1e-12, n, 1.0)


def rotation_between(a, b):
    """Minimal rotations (T, 3, 3) taking unit vectors a (T, 3) onto b (T, 3)."""
    v = np.cross(a, b)
    c = np.einsum("ti,ti->t", a, b)
    vx = np.zeros(a.shape[:1] + (3, 3))
    vx[:, 0, 1], vx[:, 0, 2], vx[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    vx[:, 1, 0], vx[:, 2, 0], vx[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(c > -1 + 1e-9, 1.0 / (1.0 + c), 0.0)
    out = np.eye(3) + vx + vx @ vx * k[:, None, None]
    opposite = c <= -1 + 1e-9
    if opposite.any():  # half turn about any axis perpendicular to a
        axis = unit(np.cross(a[opposite], np.where(np.abs(a[opposite, :1]) < 0.9,
                                                     [[1.0, 0, 0]], [[0, 1.0, 0]])))
        out[opposite] = 2 * axis[:, :, None] * axis[:, None, :] - np.eye(3)
    return out


def orthonormal(m):
    """The nearest rotations (..., 3, 3) to matrices ``m`` (..., 3, 3): any scale or shear
    in a bone's or an object's matrix dropped (polar decomposition, by SVD)."""
    u, _, vt = np.linalg.svd(np.asarray(m, dtype=np.float64))
    return u @ vt


def rotation_power(m, weight):
    """Rotations (..., 3, 3) turned ``weight`` (broadcast to (...)) of the way from the
    identity towards ``m``, about the same axis: m**0 is the identity, m**1 is m.

    The shortest way round (a rotation by more than half a turn is the one the
    other way), so blending towards a pose never spins a limb the long way.
    """
    q = matrix_to_quaternion(m)                      # w >= 0: the shorter way round
    half = np.arccos(np.clip(q[..., 0], -1.0, 1.0))
    s = np.sin(half)
    with np.errstate(divide="ignore", invalid="ignore"):
        axis = np.where(s[..., None] > 1e-12, q[..., 1:] / s[..., None], 0.0)
    scaled = half * np.asarray(weight, dtype=np.float64)
    out = np.concatenate([np.cos(scaled)[..., None], axis * np.sin(scaled)[..., None]], axis=-1)
    return quaternion_to_matrix(out)
