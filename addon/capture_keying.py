"""Capture a video and key the recognised motion onto an armature (one service).

Shared by ``./eigenmotion capture … --armature NAME`` and
``blender -b FILE --command eigenmotion capture …``. Everything that can fail
(reading the footage, the database, mapping the rig) happens before the scene
is touched; the result replaces the armature's previous capture action.
"""

import bpy
import numpy as np

from ..core.capture_service import capture_video
from ..core.errors import InputError
from ..core.rig_transfer import TARGET_MAPS, detect_target_map
from ..core.timeline import bake_segments, warp_clip
from . import keying


def capture_onto(video, database, armature, start=0, end=None, plate=None, threshold=None,
                 progress=None):
    """Capture ``video`` and key it onto the armature object named ``armature``.

    Returns
    -------
    (dict, list of Segment, dict)
        The capture JSON document, the segments, and a keying report:
        ``action``, ``bone_map``, ``frames`` (scene frame range) and
        ``keyed`` (the segments keyed with a library clip).
    """
    arm = bpy.data.objects.get(armature)
    if arm is None or arm.type != "ARMATURE":
        raise InputError(f"{armature!r} is not an armature object in this file")
    mapping_name = detect_target_map(b.name for b in arm.data.bones)  # fail before the work
    doc, segments, _ = capture_video(video, database, start=start, end=end, plate=plate,
                                     threshold=threshold, progress=progress)
    deltas, root, keyed = bake_segments(segments, doc["frame_count"] - start, first_frame=start)
    if not keyed:
        raise InputError("no segment matched a library motion that can be keyed "
                         "(all still, unknown or from BVH entries)")
    scene = bpy.context.scene
    scene_fps = scene.render.fps / scene.render.fps_base
    n_scene = max(1, int(round(deltas.shape[0] * scene_fps / doc["fps"])))
    if n_scene != deltas.shape[0]:
        deltas, root = warp_clip(deltas, root, n_scene)
    action, _ = keying.key_motion_on(arm, deltas, root, TARGET_MAPS[mapping_name],
                                     frame_start=scene.frame_start)
    scene.frame_end = scene.frame_start + n_scene - 1
    report = {"action": action.name, "bone_map": mapping_name,
              "frames": (scene.frame_start, scene.frame_end), "keyed": keyed}
    return doc, segments, report


def moving_bones(arm, frames):
    """Mapped bones whose world orientation changes over ``frames`` (for tests and reports)."""
    scene = bpy.context.scene
    before = {}
    moved = set()
    for f in frames:
        scene.frame_set(f)
        for pb in arm.pose.bones:
            m = np.array(pb.matrix)[:3, :3]
            if pb.name in before and np.abs(m - before[pb.name]).max() > 1e-3:
                moved.add(pb.name)
            before.setdefault(pb.name, m)
    return moved


CLASSES = ()
