"""The avatar's body: metaball layout, skin weights and body-variant offsets.

The surface itself is made by Blender (metaballs → one smooth closed mesh,
see :mod:`...addon.services.avatar`); everything numeric about it lives here so it
can be tested without Blender:

* :func:`metaball_elements` — the body as metaball balls and ellipsoids around
  the rest-pose bones of :mod:`.rig`;
* :func:`skin_weights` — per-vertex bone weights from distances to the bone
  segments, smoothed over the mesh so joints bend without creases;
* :func:`variant_offsets` — per-vertex displacements of the ``slim`` and
  ``heavy`` body variants (stored as shape keys).
"""

import numpy as np

from . import rig

__all__ = ["VARIANTS", "metaball_elements", "skin_weights", "variant_offsets"]

VARIANTS = ("average", "slim", "heavy")


def _chain(a, b, ra, rb, n, bulge=0.0):
    """Balls from point a (radius ra) to b (rb); ``bulge`` fattens the middle."""
    out = []
    for s in np.linspace(0.0, 1.0, n):
        r = ra + (rb - ra) * s + bulge * np.sin(np.pi * s)
        out.append({"type": "BALL", "co": tuple(np.asarray(a) + (np.asarray(b) - np.asarray(a)) * s),
                    "radius": float(r), "size": (1.0, 1.0, 1.0)})
    return out


def _ellipsoid(co, radius, size):
    return {"type": "ELLIPSOID", "co": tuple(co), "radius": float(radius), "size": tuple(size)}


def metaball_elements():
    """Metaball elements of the average body (radius = field radius, metres).

    With Blender's defaults (stiffness 2, threshold 0.6) an isolated ball's
    surface lies at about 0.58 × its radius.
    """
    els = [
        _ellipsoid((0.0, 0.005, 0.93), 0.30, (1.0, 0.68, 0.62)),    # pelvis
        _ellipsoid((0.0, 0.0, 1.08), 0.26, (1.0, 0.74, 0.8)),       # waist
        _ellipsoid((0.0, 0.0, 1.27), 0.31, (1.0, 0.72, 0.85)),      # chest
        _ellipsoid((0.0, 0.01, 1.38), 0.30, (1.05, 0.6, 0.5)),      # shoulders
        _ellipsoid((0.0, -0.012, 1.635), 0.19, (0.82, 1.0, 1.1)),   # head
    ]
    els += _chain((0.0, 0.01, 1.42), (0.0, 0.0, 1.55), 0.10, 0.09, 4)  # neck
    for sx in (1.0, -1.0):
        def m(p, sx=sx):
            return (sx * p[0], p[1], p[2])
        els += [{"type": "BALL", "co": m((0.17, 0.0, 1.385)), "radius": 0.13, "size": (1, 1, 1)}]
        els += [{"type": "BALL", "co": m((0.13, 0.0, 1.32)), "radius": 0.12, "size": (1, 1, 1)}]  # armpit
        els += _chain(m((0.19, 0.0, 1.41)), m((0.45, 0.0, 1.41)), 0.095, 0.075, 7, bulge=0.008)
        els += _chain(m((0.45, 0.0, 1.41)), m((0.70, 0.0, 1.41)), 0.075, 0.058, 6, bulge=0.006)
        els += [_ellipsoid(m((0.775, 0.0, 1.41)), 0.095, (1.0, 0.9, 0.42))]          # hand
        els += _chain(m((0.10, 0.0, 0.90)), m((0.10, -0.01, 0.50)), 0.13, 0.085, 8)   # thigh
        els += _chain(m((0.10, -0.01, 0.50)), m((0.10, 0.0, 0.11)), 0.085, 0.06, 8, bulge=0.014)
        els += _chain(m((0.10, 0.035, 0.05)), m((0.10, -0.175, 0.034)), 0.08, 0.058, 7)  # foot
    return els


def _segment_distances(verts, heads, tails):
    """Distances (n_verts, n_bones) and closest points (n_verts, n_bones, 3)."""
    ab = tails - heads
    ap = verts[:, None, :] - heads[None, :, :]
    s = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
    closest = heads[None] + s[..., None] * ab[None]
    return np.linalg.norm(verts[:, None, :] - closest, axis=-1), closest


def _vertex_neighbours(n_verts, faces):
    """Sparse adjacency as (rows, cols) index arrays from triangles (m, 3)."""
    f = np.asarray(faces, dtype=np.int64)
    rows = np.concatenate([f[:, 0], f[:, 1], f[:, 2], f[:, 1], f[:, 2], f[:, 0]])
    cols = np.concatenate([f[:, 1], f[:, 2], f[:, 0], f[:, 0], f[:, 1], f[:, 2]])
    return rows, cols


def skin_weights(verts, faces, falloff=0.025, keep=3, smooth_iterations=6):
    """Bone weights of the body mesh in the rest pose.

    Parameters
    ----------
    verts : ndarray of float, shape (n, 3)
    faces : ndarray of int, shape (m, 3)
        Triangles, used to smooth the weights along the surface.
    falloff : float
        Metres over which a farther bone's weight decays by e.
    keep : int
        Bones kept per vertex.
    smooth_iterations : int
        Laplacian smoothing passes over the surface.

    Returns
    -------
    ndarray of float32, shape (n, n_bones)
        Rows sum to 1; at most ``keep`` non-zero entries per row.
    """
    heads, tails = rig.rest_arrays()
    verts = np.asarray(verts, np.float64)
    for side, sx in (("L", 1.0), ("R", -1.0)):
        # The heel belongs to the foot, not the shin: start the foot's segment under the ankle.
        heads[rig.bone_index(f"Foot.{side}")] = (0.10 * sx, 0.05, 0.03)
    dist, _ = _segment_distances(verts, heads, tails)
    w = np.exp(-(dist - dist.min(axis=1, keepdims=True)) / falloff)
    # A bone of one side never pulls vertices across the midline (no leg-to-leg bleeding).
    side_sign = np.array([1.0 if n.endswith(".L") else -1.0 if n.endswith(".R") else 0.0
                          for n in rig.BONE_NAMES])
    w[(side_sign[None, :] * verts[:, :1]) < -0.005] = 0.0
    rows, cols = _vertex_neighbours(len(verts), faces)
    degree = np.bincount(rows, minlength=len(verts)).astype(np.float64)[:, None]
    for _ in range(smooth_iterations):
        acc = np.zeros_like(w)
        np.add.at(acc, rows, w[cols])
        w = 0.5 * w + 0.5 * acc / np.maximum(degree, 1.0)
        w[(side_sign[None, :] * verts[:, :1]) < -0.005] = 0.0
    if keep < w.shape[1]:
        cut = np.partition(w, -keep, axis=1)[:, -keep][:, None]
        w = np.where(w >= cut, w, 0.0)
    w /= w.sum(axis=1, keepdims=True)
    return w.astype(np.float32)


_SLIM = {"Hips": 0.85, "Spine": 0.8, "Chest": 0.86, "UpperChest": 0.88, "UpperLeg": 0.82,
         "LowerLeg": 0.88, "UpperArm": 0.84, "LowerArm": 0.88}
_HEAVY = {"Hips": 1.32, "Spine": 1.42, "Chest": 1.3, "UpperChest": 1.2, "UpperLeg": 1.3,
          "LowerLeg": 1.15, "UpperArm": 1.3, "LowerArm": 1.15, "Neck": 1.15}


def variant_offsets(verts, weights):
    """Per-vertex offsets of the slim and heavy variants.

    Each vertex moves along its direction from the weighted bone axes, by a
    factor per bone region (hands, feet and head keep their size); the heavy
    belly also pushes forward.

    Returns
    -------
    dict of str to ndarray of float32, shape (n, 3)
        ``{"slim": ..., "heavy": ...}``.
    """
    verts = np.asarray(verts, np.float64)
    heads, tails = rig.rest_arrays()
    _, closest = _segment_distances(verts, heads, tails)
    centre = np.einsum("nb,nbk->nk", weights.astype(np.float64), closest)
    radial = verts - centre
    out = {}
    for name, table in (("slim", _SLIM), ("heavy", _HEAVY)):
        factor = np.array([table.get(b.split(".")[0], 1.0) for b in rig.BONE_NAMES])
        scale = weights.astype(np.float64) @ factor
        off = radial * (scale - 1.0)[:, None]
        if name == "heavy":
            belly = weights[:, [rig.bone_index("Spine"), rig.bone_index("Hips")]].sum(1)
            front = np.clip(-radial[:, 1] / (np.linalg.norm(radial, axis=1) + 1e-9), 0, None)
            off[:, 1] -= 0.06 * belly * front ** 2
        out[name] = off.astype(np.float32)
    return out
