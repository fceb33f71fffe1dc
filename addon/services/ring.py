"""The virtual camera ring as real Blender cameras ("Eigenmotion Ring" collection)."""

import bpy
import mathutils
import numpy as np

from ...core.errors import InputError
from ...core.render.camera import PinholeCamera, ring_poses

RING_COLLECTION = "Eigenmotion Ring"


def make_ring(target, distance, n_azimuths, elevations, lens, resolution):
    """Replace the ring collection's cameras with a fresh ring; returns the camera objects."""
    views = ring_poses(target, distance, n_azimuths, elevations)
    coll = bpy.data.collections.get(RING_COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(RING_COLLECTION)
    if coll.name not in bpy.context.scene.collection.children:
        bpy.context.scene.collection.children.link(coll)
    for obj in list(coll.objects):
        data = obj.data
        bpy.data.objects.remove(obj)
        if data is not None and data.users == 0:
            bpy.data.cameras.remove(data)
    cams = []
    for view in views:
        name = f"EM_Cam_az{view.azimuth_deg:03.0f}_el{view.elevation_deg:+03.0f}"
        data = bpy.data.cameras.new(name)
        data.lens = lens
        data.sensor_fit = "AUTO"
        obj = bpy.data.objects.new(name, data)
        obj.matrix_world = mathutils.Matrix(view.matrix_world.tolist())
        obj["eigenmotion_view"] = (view.azimuth_deg, view.elevation_deg)
        obj["eigenmotion_resolution"] = tuple(int(r) for r in resolution)
        coll.objects.link(obj)
        cams.append(obj)
    return cams


def ring_cameras(resolution=None):
    """Ring camera objects and their :class:`PinholeCamera` models, in ring order.

    Raises
    ------
    InputError
        The ring collection is missing or holds no cameras.
    """
    coll = bpy.data.collections.get(RING_COLLECTION)
    objs = [o for o in (coll.objects if coll else []) if o.type == "CAMERA"]
    if not objs:
        raise InputError(f"the camera ring is empty: collection {RING_COLLECTION!r} holds no cameras")
    objs.sort(key=lambda o: (tuple(o.get("eigenmotion_view", (0.0, 0.0)))[::-1], o.name))
    models = []
    for obj in objs:
        res = tuple(resolution or obj.get("eigenmotion_resolution", (160, 160)))
        d = obj.data
        if d.type != "PERSP":
            raise InputError(f"ring camera {obj.name!r} is {d.type.lower()}; only perspective is supported")
        models.append(PinholeCamera(np.array(obj.matrix_world), d.lens, d.sensor_width,
                                    d.sensor_height, d.sensor_fit, res, (d.shift_x, d.shift_y)))
    return objs, models
