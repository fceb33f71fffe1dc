"""3D actions of database entries → avatar motion clips, for keying what capture found.

A database entry names the action capture keys for it: a library action
``EM_<motion>`` (rebuilt from code, exact), or any action of the Eigenmotion
rig in the open file — one the user keyed or imported for a motion taught from
footage. Such an action is played on a temporary copy of the rig and read back
as world rotations and a hips path, so any rotation mode, constraint or IK in
it is honoured. Such an action is one-shot (played at its own speed, then
held) unless its Blender "Cyclic Animation" flag is on (``Action.use_cyclic``):
then it loops at the footage's pace.
"""

import bpy
import numpy as np

from ...core.avatar import rig
from ...core.avatar.motion_library import MotionClip, MotionSpec, build_clip, clip_id_of
from ...core.transfer.timeline import library_clip
from . import avatar
from .action_api import assign_action

__all__ = ["sample_action", "clip_resolver"]


def sample_action(action):
    """Play ``action`` on a temporary Eigenmotion rig; returns a :class:`MotionClip`."""
    scene = bpy.context.scene
    frame = scene.frame_current
    coll = bpy.data.collections.new("EM_sample")
    scene.collection.children.link(coll)
    arm = avatar.build_armature(coll)
    try:
        assign_action(arm, action)
        first, last = (int(round(v)) for v in action.frame_range)
        rest = np.array([np.array(arm.data.bones[n].matrix_local)[:3, :3] for n in rig.BONE_NAMES])
        hips_rest = np.array(arm.data.bones["Hips"].head_local)
        n = last - first + 1
        deltas = np.empty((n, len(rig.BONES), 3, 3))
        root = np.empty((n, 3))
        for t in range(n):
            scene.frame_set(first + t)
            for i, name in enumerate(rig.BONE_NAMES):
                deltas[t, i] = np.array(arm.pose.bones[name].matrix)[:3, :3] @ rest[i].T
            root[t] = np.array(arm.pose.bones["Hips"].head) - hips_rest
    finally:
        data = arm.data
        bpy.data.objects.remove(arm)
        bpy.data.armatures.remove(data)
        bpy.data.collections.remove(coll)
        scene.frame_set(frame)
    meta = action.get("eigenmotion")
    fps = float(meta["fps"]) if meta and "fps" in meta else scene.render.fps / scene.render.fps_base
    # Blender's own "Cyclic Animation" flag says a user action loops (a gait, a wave):
    # capture then plays it at the footage's pace; otherwise it is one-shot.
    cyclic = bool(getattr(action, "use_cyclic", False))
    return MotionClip(MotionSpec(action.name, action.name, "action of the open file", n / fps,
                                 loops=cyclic, root_motion=cyclic), deltas, root, fps)


def clip_resolver(entries):
    """``clip_for(segment)`` for :func:`..core.transfer.timeline.bake_segments`: the segment's matched
    entry's action — library ones from code, others from the open file (sampled once)."""
    cache = {}

    def clip_for(segment):
        if not segment.accepted or not 0 <= segment.entry_id < len(entries):
            return library_clip(segment)
        name = entries[segment.entry_id].action
        clip_id = clip_id_of(name)
        if clip_id is not None:
            return build_clip(clip_id)
        action = bpy.data.actions.get(name)
        if action is None:
            return library_clip(segment)
        if name not in cache:
            cache[name] = sample_action(action)
        return cache[name]
    return clip_for
