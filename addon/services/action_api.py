"""Actions and F-curves on every supported Blender (4.2 LTS, 4.4/4.5, 5.0): the one home.

Blender 4.4 made actions layered: F-curves live in a channelbag per slot
(4.4/4.5 reach it through the layer's keyframe strip, 5.0 through
``bpy_extras.anim_utils``), and 5.0 removed ``Action.fcurves``; 4.2 keeps
F-curves on the action itself. Which API exists is detected, never read off
the version number.
"""

import numpy as np

__all__ = ["new_fcurve_maker", "set_keys", "assign_action"]


def new_fcurve_maker(action, obj):
    """(slot, new_fcurve(path, index, group)) for ``obj`` in ``action``.

    Blender 4.4+ keeps F-curves in a channelbag per slot of a layered action
    (5.0 removed ``Action.fcurves``); 4.2 has them on the action itself.
    """
    if hasattr(action, "slots"):
        from bpy_extras import anim_utils

        slot = action.slots.new(id_type="OBJECT", name=obj.name)
        if hasattr(anim_utils, "action_ensure_channelbag_for_slot"):   # 5.0
            bag = anim_utils.action_ensure_channelbag_for_slot(action, slot)
        else:                                                          # 4.4, 4.5
            layer = action.layers[0] if action.layers else action.layers.new("Layer")
            strip = layer.strips[0] if layer.strips else layer.strips.new(type="KEYFRAME")
            bag = strip.channelbag(slot, ensure=True)

        def new_fcurve(path, index, group):
            try:
                return bag.fcurves.new(path, index=index, group_name=group)
            except TypeError:  # 4.4/4.5 take no group here: attach it afterwards
                fc = bag.fcurves.new(path, index=index)
                fc.group = bag.groups.get(group) or bag.groups.new(group)
                return fc
        return slot, new_fcurve
    return None, lambda path, index, group: action.fcurves.new(path, index=index, action_group=group)


def set_keys(new_fcurve, path, index, group, frames, values):
    """Key ``values`` at ``frames`` on a new F-curve ``path[index]`` in ``group``, linear."""
    fc = new_fcurve(path, index, group)
    fc.keyframe_points.add(len(frames))
    fc.keyframe_points.foreach_set("co", np.column_stack([frames, values]).ravel())
    # Every frame is keyed: linear keeps the in-betweens on the authored path.
    fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))
    fc.update()


def assign_action(arm, action, slot=None):
    """Play ``action`` on ``arm`` (choosing its slot on Blender 4.4+)."""
    arm.animation_data_create()
    arm.animation_data.action = action
    if hasattr(arm.animation_data, "action_slot"):
        arm.animation_data.action_slot = slot or action.slots[0]
