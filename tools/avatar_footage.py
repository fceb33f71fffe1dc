"""Synthetic footage of the bundled avatar, for tests, benchmarks and README pictures.

A developer helper, not shipped in the extension; it needs the ``eigenmotion``
package loaded (``tools.package_alias.load_package``) and the bpy module.

The avatar (any body variant) plays a library motion — or any keyed
performance (:func:`film_avatar`) — seen by a perspective camera, painted over
a textured room with sensor noise, and written as an MJPG video next to its
clean background plate.
"""

import bpy
import cv2
import numpy as np

from eigenmotion.addon.services import avatar
from eigenmotion.addon.services.action_api import assign_action
from eigenmotion.addon.services.database_build import ASSET_BLEND
from eigenmotion.core.render.camera import PinholeCamera, look_at
from eigenmotion.core.render.raster import ClosedMeshRasteriser


def open_avatar(variant="heavy"):
    """(armature, body) of the bundled avatar opened fresh, with a body variant set."""
    avatar.open_bundled_avatar(ASSET_BLEND)
    arm = bpy.data.objects[avatar.ARMATURE_NAME]
    body = bpy.data.objects[avatar.BODY_NAME]
    if variant != "average":
        body.data.shape_keys.key_blocks[variant].value = 1.0
    return arm, body


def film_avatar(body, cam, frames, path, fps=30.0, seed=0, room=None):
    """Write the avatar's silhouette at scene ``frames`` through ``cam`` (PinholeCamera) as a
    video over ``room`` (an (h, w, 3) uint8 picture; default a texture of blurred noise) with
    sensor noise; the room alone goes to ``<name>.plate.png``. The current file is replaced
    by a fresh empty one afterwards."""
    size = tuple(cam.resolution)
    _, tris = avatar.mesh_arrays(body.data)
    fast = ClosedMeshRasteriser(tris)
    rng = np.random.default_rng(seed)
    if room is None:
        room = cv2.GaussianBlur(rng.integers(60, 200, (size[1], size[0], 3)).astype(np.uint8),
                                (0, 0), 3)
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
    # Saturated clothes on a grey room: the silhouette is the test, not the colour.
    colour = ((40, 70, 150), (150, 60, 40), (40, 140, 60))[seed % 3]
    try:
        for f in frames:
            bpy.context.scene.frame_set(f)
            mask = fast.render_cameras(avatar.evaluated_vertices(body), [cam],
                                       (size[1], size[0]))[0] > 0
            img = room.copy()
            img[mask] = colour
            noisy = img.astype(np.int16) + rng.normal(0, 4, img.shape)
            writer.write(np.clip(noisy, 0, 255).astype(np.uint8))
    finally:
        writer.release()
    cv2.imwrite(str(path.with_suffix(".plate.png")), room)
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


def render_avatar_footage(motion, path, azimuth=22.5, elevation=15.0, variant="heavy",
                          size=(320, 240), still_frames=20, seed=0, distance=6.0, fps=30.0,
                          target=(0.0, -0.3, 0.8)):
    """Write a video of the avatar playing ``motion``; returns (frame count, motion frames).

    The person stands still for ``still_frames`` before and after the motion;
    ``motion frames`` is the 0-based (first, last) frame of the motion itself.
    A clean plate is written beside the video as ``<name>.plate.png``.
    The current file is replaced by a fresh empty one afterwards.
    """
    arm, body = open_avatar(variant)
    action = bpy.data.actions[avatar.ACTION_PREFIX + motion]
    assign_action(arm, action)
    a, e = np.radians(azimuth), np.radians(elevation)
    target = np.asarray(target, dtype=float)   # what the camera looks at (metres)
    eye = target + distance * np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])
    cam = PinholeCamera(look_at(eye, target), 30.0, 36.0, 24.0, "AUTO", size)
    last = int(action.frame_end)
    frames = [1] * still_frames + list(range(1, last + 1)) + [last] * still_frames
    film_avatar(body, cam, frames, path, fps, seed)
    return len(frames), (still_frames, still_frames + last - 1)
