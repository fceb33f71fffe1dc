"""Hole-free silhouettes of triangle meshes, and simple camera views.

``cv2.fillPoly`` given many triangles at once fills by the even–odd rule, so
where two triangles overlap (an arm in front of the body) it leaves a hole.
Here every triangle is tested on its own, vectorised over triangles.
"""

import numpy as np

from ..errors import InputError

__all__ = ["rasterise_silhouette", "rasterise_views", "orthographic_view"]

# Neighbouring triangles evaluate their shared edge in float32 from opposite ends, so a
# pixel centre on it can land a hair outside both: a tolerance in edge-function units
# (pixels², i.e. ~1e-3 px for a 1 px edge) keeps meshes watertight.
_EDGE_EPS = np.float32(1e-3)

_SUBPIXEL_BITS = 4


def rasterise_silhouette(points, triangles, shape, cull_backfaces=True):
    """Binary mask of the union of projected triangles, sampled at pixel centres.

    Parameters
    ----------
    points : ndarray of float, shape (n, 2)
        Vertex positions in pixels (x right, y down; pixel (i, j) has its
        centre at (j + 0.5, i + 0.5)).
    triangles : ndarray of int, shape (m, 3)
    shape : (int, int)
        (height, width) of the mask.
    cull_backfaces : bool, default True
        Skip triangles wound clockwise on screen (facing away from a camera
        that sees counter-clockwise front faces). A closed mesh's silhouette
        is unchanged and half the work is saved.

    Returns
    -------
    ndarray of uint8, shape (height, width)
        255 where a pixel centre lies inside (or on the edge of) a triangle.

    Notes
    -----
    Edges are inclusive, so two triangles sharing an edge leave no crack, and
    every triangle is tested on its own, so overlaps never cancel (the
    even–odd artefact of filling many polygons in one ``cv2.fillPoly``).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"points must have shape (n, 2), got {pts.shape}")
    return rasterise_views(pts[None], triangles, shape, cull_backfaces)[0]


def rasterise_views(points, triangles, shape, cull_backfaces=True):
    """Silhouettes of one mesh seen by several cameras, in one vectorised pass.

    Parameters
    ----------
    points : ndarray of float, shape (n_views, n, 2)
        Vertex pixel positions per view; NaN marks a vertex behind the camera
        (its triangles are dropped).
    triangles : ndarray of int, shape (m, 3)
    shape : (int, int)
    cull_backfaces : bool

    Returns
    -------
    ndarray of uint8, shape (n_views, height, width)

    Notes
    -----
    Every (view, triangle) pair is tested on its own; pairs are batched by
    bounding-box size, and most cover a few pixels, so the work is a handful
    of numpy passes whatever the number of views.
    """
    pts = np.asarray(points, dtype=np.float32)
    tris = np.asarray(triangles, dtype=np.int64)
    if pts.ndim != 3 or pts.shape[2] != 2 or tris.ndim != 2 or tris.shape[1] != 3:
        raise InputError("points must be (n_views, n, 2) and triangles (m, 3)")
    if tris.size and (tris.min() < 0 or tris.max() >= pts.shape[1]):
        raise InputError(f"triangles index vertices outside 0..{pts.shape[1] - 1}")
    if np.isinf(pts).any():
        raise InputError("points contain infinite values")
    n_views = pts.shape[0]
    h, w = shape
    mask = np.zeros(n_views * h * w, dtype=np.uint8)
    if tris.size == 0 or n_views == 0:
        return mask.reshape(n_views, h, w)
    # Corner coordinates as (3, views * m) arrays: contiguous rows keep numpy's passes cheap.
    xs = pts[:, :, 0][:, tris.T].transpose(1, 0, 2).reshape(3, -1)
    ys = pts[:, :, 1][:, tris.T].transpose(1, 0, 2).reshape(3, -1)
    view = np.repeat(np.arange(n_views, dtype=np.int64), tris.shape[0])
    area = (xs[1] - xs[0]) * (ys[2] - ys[0]) - (ys[1] - ys[0]) * (xs[2] - xs[0])
    # y points down on screen: counter-clockwise in the camera's view has negative area here.
    with np.errstate(invalid="ignore"):
        keep = area < 0 if cull_backfaces else area != 0
    keep &= np.isfinite(area)
    xs, ys, sign, view = xs[:, keep], ys[:, keep], np.sign(area[keep]), view[keep]
    x_lo = np.maximum(np.ceil(np.minimum(np.minimum(xs[0], xs[1]), xs[2]) - 0.5), 0)
    y_lo = np.maximum(np.ceil(np.minimum(np.minimum(ys[0], ys[1]), ys[2]) - 0.5), 0)
    x_hi = np.minimum(np.floor(np.maximum(np.maximum(xs[0], xs[1]), xs[2]) - 0.5), w - 1)
    y_hi = np.minimum(np.floor(np.maximum(np.maximum(ys[0], ys[1]), ys[2]) - 0.5), h - 1)
    size = (np.maximum(x_hi - x_lo, y_hi - y_lo) + 1).astype(np.int64)
    box = np.stack([x_lo, y_lo, x_hi, y_hi]).astype(np.int64)
    box[1] += view * h  # views stacked vertically in one mask: index = row * w + column
    box[3] += view * h
    order = np.argsort(size, kind="stable")
    sorted_size = size[order]
    start = np.searchsorted(sorted_size, 1, side="left")   # size <= 0: nothing on screen
    for cap in (1, 2, 4, 8, 16, 32):
        end = np.searchsorted(sorted_size, cap, side="right")
        if end > start:
            sel = order[start:end]
            _cover(mask, w, xs[:, sel], ys[:, sel] + (view[sel] * h).astype(np.float32), sign[sel],
                   box[:, sel], cap)
        start = end
    for i in order[start:]:
        _cover(mask, w, xs[:, i:i + 1], ys[:, i:i + 1] + np.float32(view[i] * h), sign[i:i + 1],
               box[:, i:i + 1], int(size[i]))
    return mask.reshape(n_views, h, w)


def _cover(mask, width, xs, ys, sign, box, cap, chunk=50000):
    """Set the pixels whose centres fall in each triangle, within a cap×cap box."""
    gy, gx = np.divmod(np.arange(cap * cap, dtype=np.int64), cap)
    for s in range(0, xs.shape[1], chunk):
        x, y, sg, b = xs[:, s:s + chunk, None], ys[:, s:s + chunk, None], sign[s:s + chunk, None], \
            box[:, s:s + chunk, None]
        px, py = b[0] + gx, b[1] + gy
        inside = (px <= b[2]) & (py <= b[3])
        cx, cy = px.astype(np.float32) + 0.5, py.astype(np.float32) + 0.5
        for i, j in ((0, 1), (1, 2), (2, 0)):
            inside &= sg * ((x[j] - x[i]) * (cy - y[i]) - (y[j] - y[i]) * (cx - x[i])) >= -_EDGE_EPS
        mask[(py * width + px)[inside]] = 255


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


class ClosedMeshRasteriser:
    """Fast silhouettes of a closed, consistently wound triangle mesh.

    The silhouette is the union of front-facing triangles. On a closed
    surface, the edges between a front- and a back-facing triangle (the
    contour), oriented as in their front-facing triangle, wind around every
    point once per front-facing layer above it; so filling the contour with
    the *non-zero* winding rule is exactly that union, at the cost of the few
    hundred contour edges instead of thousands of triangles. (Even–odd
    filling of the same contour would punch a hole wherever an arm crosses
    the body: two layers.)

    Parameters
    ----------
    triangles : ndarray of int, shape (m, 3)
        Counter-clockwise seen from outside.

    Raises
    ------
    InputError
        The mesh is not closed (an edge without exactly two faces) or its
        faces are not consistently wound; use :func:`rasterise_views` then.
    """

    def __init__(self, triangles):
        tris = np.asarray(triangles, dtype=np.int64)
        if tris.ndim != 2 or tris.shape[1] != 3 or tris.shape[0] == 0:
            raise InputError("triangles must be a non-empty (m, 3) array")
        directed = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
        face = np.tile(np.arange(tris.shape[0]), 3)
        key = np.minimum(directed[:, 0], directed[:, 1]) * (tris.max() + 1) + \
            np.maximum(directed[:, 0], directed[:, 1])
        order = np.argsort(key, kind="stable")
        key_sorted = key[order]
        if key_sorted.size % 2 or not (key_sorted[0::2] == key_sorted[1::2]).all():
            raise InputError("the mesh is not closed: every edge must belong to exactly two faces")
        first, second = order[0::2], order[1::2]
        if not (directed[first, 0] == directed[second, 1]).all():
            raise InputError("the mesh's faces are not consistently wound")
        self.triangles = tris
        self.edges_ = directed[first]           # oriented as in face_a_
        self.face_a_ = face[first]
        self.face_b_ = face[second]

    def render(self, points, shape):
        """Silhouettes, uint8 (n_views, height, width), from pixel positions (n_views, n, 2).

        Views with a vertex behind the camera (NaN) fall back to the
        triangle-by-triangle :func:`rasterise_views`.
        """
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 3 or pts.shape[2] != 2:
            raise InputError(f"points must have shape (n_views, n, 2), got {pts.shape}")
        h, w = shape
        finite = np.isfinite(pts).all(axis=(1, 2))
        out = np.zeros((pts.shape[0], h, w), dtype=np.uint8)
        if finite.any():
            out[finite] = self._render_finite(pts[finite], h, w)
        if not finite.all():
            out[~finite] = rasterise_views(pts[~finite], self.triangles, shape)
        return out

    def render_cameras(self, vertices, cameras, shape):
        """Silhouettes of the mesh at ``vertices`` seen by perspective cameras.

        Parameters
        ----------
        vertices : ndarray of float, shape (n, 3)
            World positions (one frame of the deformed mesh).
        cameras : sequence of :class:`~.camera.PinholeCamera`
        shape : (int, int)
            (height, width); should match the cameras' resolution.

        Returns
        -------
        ndarray of uint8, shape (n_cameras, height, width)
        """
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 3 or not np.isfinite(v).all():
            raise InputError("vertices must be finite, of shape (n, 3)")
        from .camera import project_many

        inv = np.linalg.inv(np.stack([np.asarray(c.matrix_world, dtype=np.float64) for c in cameras]))
        depth = -(v @ inv[:, 2, :3].T + inv[:, 2, 3])          # (n, views)
        if (depth <= 0).any():  # a vertex behind some camera: no closed contour there
            return rasterise_views(project_many(cameras, v), self.triangles, shape)
        t = self.triangles
        normal = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
        offset = np.einsum("ij,ij->i", normal, v[t[:, 0]])
        eyes = np.stack([np.asarray(c.matrix_world)[:3, 3] for c in cameras])
        # A face is seen from its front when the eye is on its outer side: n·eye > n·v0.
        # Per edge and camera this is one small matrix product, with no per-view gathers.
        fa = ((normal[self.face_a_] @ eyes.T) > offset[self.face_a_, None]).T
        fb = ((normal[self.face_b_] @ eyes.T) > offset[self.face_b_, None]).T
        intr = np.array([c.intrinsics() for c in cameras])
        # Camera-space x and z of every vertex in every camera: one matrix product.
        rows = inv[:, [0, 2], :3].reshape(-1, 3)                  # (views * 2, 3)
        cam = v @ rows.T + inv[:, [0, 2], 3].reshape(-1)          # (n, views * 2)
        cam_y = v @ inv[:, 1, :3].T + inv[:, 1, 3]                 # (n, views)

        def project(view, vid):
            """Pixel positions of vertices ``vid`` in cameras ``view`` (index pairs)."""
            z = cam[vid, 2 * view + 1]
            k = intr[view, 0] / z
            return intr[view, 1] - cam[vid, 2 * view] * k, intr[view, 2] + cam_y[vid, view] * k

        return self._fill_contours(project, fa, fb, len(cameras), shape)

    def _render_finite(self, p, h, w):
        x, y = p[:, :, 0], p[:, :, 1]
        t = self.triangles
        area = (x[:, t[:, 1]] - x[:, t[:, 0]]) * (y[:, t[:, 2]] - y[:, t[:, 0]]) - \
            (y[:, t[:, 1]] - y[:, t[:, 0]]) * (x[:, t[:, 2]] - x[:, t[:, 0]])
        front = area < 0                     # counter-clockwise in the view (y down on screen)

        def project(view, vid):
            return x[view, vid], y[view, vid]

        return self._fill_contours(project, front[:, self.face_a_], front[:, self.face_b_],
                                   p.shape[0], (h, w))

    def _fill_contours(self, project, fa, fb, n_views, shape):
        """Non-zero fill of the contour edges.

        ``fa``/``fb`` (n_views, n_edges) say whether each edge's two faces face
        the camera; ``project(view, vertex)`` gives pixel (x, y) for index pairs.
        """
        h, w = shape
        view, e = np.nonzero(fa != fb)       # contour edges of every view
        a_front = fa[view, e]
        start_v = np.where(a_front, self.edges_[e, 0], self.edges_[e, 1])  # as the front face
        end_v = np.where(a_front, self.edges_[e, 1], self.edges_[e, 0])
        x0, y0 = project(view, start_v)
        x1, y1 = project(view, end_v)
        # Rows whose pixel-centre line y = r + 0.5 the edge crosses, half-open in y.
        r0 = np.clip(np.ceil(np.minimum(y0, y1) - 0.5), 0, h).astype(np.int64)
        r1 = np.clip(np.ceil(np.maximum(y0, y1) - 0.5), 0, h).astype(np.int64)
        count = np.maximum(r1 - r0, 0)
        if count.sum() == 0:
            return np.zeros((n_views, h, w), dtype=np.uint8)
        idx = np.repeat(np.arange(count.size), count)
        row = np.repeat(r0, count) + (np.arange(idx.size) - np.repeat(np.cumsum(count) - count, count))
        yc = row + 0.5
        xe = x0[idx] + (yc - y0[idx]) * (x1[idx] - x0[idx]) / (y1[idx] - y0[idx])
        wind = np.where(y1[idx] > y0[idx], 1, -1)
        row = row + view[idx] * h            # views stacked vertically
        order = np.lexsort((xe, row))
        row, xe, wind = row[order], xe[order], wind[order]
        # Winding number after each crossing, restarted on every row.
        csum = np.cumsum(wind)
        first = np.flatnonzero(np.r_[True, row[1:] != row[:-1]])
        base = np.repeat(csum[first] - wind[first], np.diff(np.r_[first, row.size]))
        span = ((csum - base) != 0) & np.r_[row[1:] == row[:-1], False]
        nxt = np.r_[xe[1:], xe[-1]]
        col0 = np.clip(np.ceil(xe[span] - 0.5), 0, w).astype(np.int64)
        col1 = np.clip(np.ceil(nxt[span] - 0.5), 0, w).astype(np.int64)
        length = np.maximum(col1 - col0, 0)
        first_px = row[span] * w + col0
        total = int(length.sum())
        # Write the spans' pixels directly: work in proportion to the silhouette's area.
        pixel = np.repeat(first_px - (np.cumsum(length) - length), length) + np.arange(total)
        out = np.zeros(n_views * h * w, dtype=np.uint8)
        out[pixel] = 255
        return out.reshape(n_views, h, w)
