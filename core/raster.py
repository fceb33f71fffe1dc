"""Hole-free silhouettes of triangle meshes.

``cv2.fillPoly`` given many triangles at once fills by the even–odd rule, so
where two triangles overlap (an arm in front of the body) it leaves a hole.
Each triangle is filled on its own here, after back-face culling.
"""

import cv2
import numpy as np

from .errors import InputError

__all__ = ["rasterise_silhouette", "orthographic_view"]

_SUBPIXEL_BITS = 4


def rasterise_silhouette(points, triangles, shape, cull_backfaces=True):
    """Binary mask of the union of projected triangles.

    Parameters
    ----------
    points : ndarray of float, shape (n, 2)
        Vertex positions in pixels (x right, y down).
    triangles : ndarray of int, shape (m, 3)
    shape : (int, int)
        (height, width) of the mask.
    cull_backfaces : bool, default True
        Skip triangles wound clockwise on screen (they face away from a
        camera looking at counter-clockwise front faces); a closed mesh's
        silhouette is unchanged and half the triangles are skipped.

    Returns
    -------
    ndarray of uint8, shape (height, width)
        255 inside, 0 outside.
    """
    pts = np.asarray(points, dtype=np.float64)
    tris = np.asarray(triangles, dtype=np.int64)
    if pts.ndim != 2 or pts.shape[1] != 2 or tris.ndim != 2 or tris.shape[1] != 3:
        raise InputError("points must be (n, 2) and triangles (m, 3)")
    if not np.isfinite(pts).all():
        raise InputError("points contain NaN or infinite values")
    mask = np.zeros(shape, dtype=np.uint8)
    if tris.size == 0:
        return mask
    corners = pts[tris]
    if cull_backfaces:
        e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
        # y points down on screen, so counter-clockwise in the world is a negative cross here.
        corners = corners[(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) <= 0]
    h, w = shape
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    visible = (hi[:, 0] >= 0) & (hi[:, 1] >= 0) & (lo[:, 0] < w) & (lo[:, 1] < h)
    fixed = np.round(corners[visible] * (1 << _SUBPIXEL_BITS)).astype(np.int32)
    for tri in fixed:
        cv2.fillConvexPoly(mask, tri, 255, lineType=cv2.LINE_8, shift=_SUBPIXEL_BITS)
    return mask


def orthographic_view(vertices, azimuth_deg, elevation_deg=0.0):
    """Screen coordinates (x right, y up, depth) of an orthographic camera.

    Azimuth 0 looks at the avatar's front (camera on −y looking towards +y);
    positive azimuth moves the camera towards the avatar's left (+x).
    Elevation is the camera's height angle (positive: looking down).

    Returns
    -------
    ndarray of float64, shape (n, 3)
    """
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    forward = np.array([-np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), -np.sin(el)])
    right = np.array([np.cos(az), np.sin(az), 0.0])
    up = np.cross(right, forward)
    v = np.asarray(vertices, dtype=np.float64)
    return np.stack([v @ right, v @ up, v @ forward], axis=1)
