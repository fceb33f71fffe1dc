"""Silhouette rasterisers against a brute-force oracle (Blender's renderer: test_database_build)."""

import cv2
import numpy as np
import pytest

from eigenmotion.core import InputError
from eigenmotion.core.render.raster import ClosedMeshRasteriser, rasterise_silhouette, rasterise_views


def brute_force(points, triangles, shape, cull):
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]] + 0.5
    out = np.zeros(shape, bool)
    for t in triangles:
        a, b, c = points[t]
        area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        if area == 0 or (cull and area > 0):
            continue
        def edge(p, q):
            return (q[0] - p[0]) * (yy - p[1]) - (q[1] - p[1]) * (xx - p[0])
        e = np.stack([edge(a, b), edge(b, c), edge(c, a)])
        out |= (e >= 0).all(0) if area > 0 else (e <= 0).all(0)
    return out


def sphere(n_lat=14, n_lon=24, centre=(0.0, 0.0, 0.0), radius=1.0):
    """Closed UV sphere, counter-clockwise seen from outside: (vertices (n, 3), triangles)."""
    verts = [(0, 0, radius), (0, 0, -radius)]
    for i in range(1, n_lat):
        th = np.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * np.pi * j / n_lon
            verts.append((radius * np.sin(th) * np.cos(ph), radius * np.sin(th) * np.sin(ph),
                          radius * np.cos(th)))
    ring = lambda i, j: 2 + (i - 1) * n_lon + j % n_lon  # noqa: E731
    tris = []
    for j in range(n_lon):
        tris.append((0, ring(1, j), ring(1, j + 1)))
        tris.append((1, ring(n_lat - 1, j + 1), ring(n_lat - 1, j)))
        for i in range(1, n_lat - 1):
            tris.append((ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)))
            tris.append((ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)))
    return np.array(verts) + centre, np.array(tris)


def front_view(verts, scale=20.0, offset=(32.0, 32.0)):
    """Camera on -y looking at +y: screen x = world x, screen y (down) = -z."""
    return np.column_stack([offset[0] + verts[:, 0] * scale, offset[1] - verts[:, 2] * scale])


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("cull", [False, True])
def test_matches_brute_force_on_overlapping_triangles(seed, cull):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-6, 70, (200, 2))
    tris = rng.integers(0, 200, (300, 3))
    got = rasterise_silhouette(pts, tris, (64, 64), cull_backfaces=cull) > 0
    np.testing.assert_array_equal(got, brute_force(pts, tris, (64, 64), cull))


def test_overlaps_leave_no_even_odd_hole():
    # Two overlapping squares: fillPoly's even-odd rule empties the overlap.
    square = lambda x, y: [(x, y), (x + 20, y), (x + 20, y + 20), (x, y + 20)]  # noqa: E731
    pts = np.array(square(10, 10) + square(20, 20), dtype=float)
    tris = np.array([[0, 2, 1], [0, 3, 2], [4, 6, 5], [4, 7, 6]])
    ours = rasterise_silhouette(pts, tris, (48, 48), cull_backfaces=False)
    even_odd = np.zeros((48, 48), np.uint8)
    cv2.fillPoly(even_odd, [pts[:4].astype(np.int32), pts[4:].astype(np.int32)], 255)
    assert even_odd[22, 27] == 0 and ours[22, 27] == 255
    assert ours[15, 15] == 255 and ours[35, 35] == 255 and ours[5, 5] == 0


def test_closed_mesh_contour_fill_equals_triangle_union():
    # Two overlapping spheres (one in front of the other): the overlap has two layers.
    a, ta = sphere(centre=(-0.4, 0.0, 0.0))
    b, tb = sphere(centre=(0.5, -1.5, 0.3), radius=0.8)
    verts, tris = np.vstack([a, b]), np.vstack([ta, tb + len(a)])
    fast = ClosedMeshRasteriser(tris)
    views = np.stack([front_view(verts), front_view(verts, 15.0, (30.5, 33.2))])
    got = fast.render(views, (64, 64))
    want = rasterise_views(views, tris, (64, 64))
    np.testing.assert_array_equal(got, want)
    assert (got[0] > 0).sum() > 500


def test_closed_mesh_rasteriser_refuses_open_meshes():
    verts, tris = sphere()
    with pytest.raises(InputError, match="not closed"):
        ClosedMeshRasteriser(tris[:-1])
    flipped = tris.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(InputError, match="not consistently wound"):
        ClosedMeshRasteriser(flipped)


def test_bad_raster_input():
    with pytest.raises(InputError, match="points must have shape"):
        rasterise_silhouette(np.zeros((3, 3)), np.zeros((1, 3), int), (8, 8))
    with pytest.raises(InputError, match="outside 0..2"):
        rasterise_silhouette(np.zeros((3, 2)), np.array([[0, 1, 5]]), (8, 8))
    with pytest.raises(InputError, match="infinite"):
        rasterise_silhouette(np.full((3, 2), np.inf), np.array([[0, 1, 2]]), (8, 8))
