"""Export a keyed armature's animation as BVH (Blender's own exporter)."""

import pathlib

import bpy

from ...core.errors import InputError


def export_bvh(armature, path, frame_start=None, frame_end=None):
    """Write ``armature``'s current animation to ``path`` as BVH; returns the path.

    The frame range defaults to the scene's. Raises :class:`InputError` for a
    missing armature, an unanimated one, or an unwritable path.
    """
    arm = bpy.data.objects.get(armature) if isinstance(armature, str) else armature
    if arm is None or arm.type != "ARMATURE":
        raise InputError(f"{armature!r} is not an armature object in this file")
    ad = arm.animation_data
    if ad is None or (ad.action is None and not len(ad.nla_tracks)):
        raise InputError(f"armature {arm.name!r} has no animation to export")
    path = pathlib.Path(bpy.path.abspath(str(path)))
    if not path.parent.is_dir():
        raise InputError(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    scene = bpy.context.scene
    start = scene.frame_start if frame_start is None else frame_start
    end = scene.frame_end if frame_end is None else frame_end
    view_layer = bpy.context.view_layer
    previous = view_layer.objects.active
    selected = [o for o in view_layer.objects if o.select_get()]
    try:
        for o in selected:
            o.select_set(False)
        view_layer.objects.active = arm
        arm.select_set(True)
        bpy.ops.export_anim.bvh(filepath=str(path), frame_start=start, frame_end=end,
                                rotate_mode="NATIVE", root_transform_only=False)
    finally:
        arm.select_set(False)
        for o in selected:
            o.select_set(True)
        view_layer.objects.active = previous
    return path
