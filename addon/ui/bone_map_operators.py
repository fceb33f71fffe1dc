"""Bone-map editing: fill from a preset, save to and load from JSON presets."""

import bpy

from ...core.errors import InputError
from ...core.transfer.avatar_to_character import TARGET_MAPS, detect_target_map, load_bone_map, save_bone_map
from .operator_base import ReportingOperator


def settings_map(settings):
    """The panel's bone map as a dict (avatar → character bone), or None if empty."""
    pairs = {p.avatar: p.target for p in settings.bone_map if p.target}
    return pairs or None


def fill_map(settings, mapping):
    settings.bone_map.clear()
    for avatar, target in mapping.items():
        pair = settings.bone_map.add()
        pair.avatar, pair.target = avatar, target


class _BoneMapOperator(ReportingOperator):
    """Edits the scene's bone map: ``edit(settings)`` returns the message."""

    def run(self, context):
        return self.edit(context.scene.eigenmotion)


class EIGENMOTION_OT_fill_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Fill the bone map from the chosen preset (or the one that fits the character)"""

    bl_idname = "eigenmotion.fill_bone_map"
    bl_label = "Fill Bone Map"

    def edit(self, s):
        key = s.bone_map_preset
        if key == "AUTO":
            if s.target is None:
                raise InputError("Choose the character armature to detect its bone map")
            key = detect_target_map(b.name for b in s.target.data.bones)
        fill_map(s, TARGET_MAPS[key])
        return f"Bone map filled from the {key} preset ({len(s.bone_map)} bones)"


class EIGENMOTION_OT_save_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Save the bone map as a JSON preset"""

    bl_idname = "eigenmotion.save_bone_map"
    bl_label = "Save Bone Map"

    def edit(self, s):
        if not s.bone_map_path:
            raise InputError("Choose a bone map file first")
        mapping = settings_map(s)
        if mapping is None:
            raise InputError("The bone map is empty: fill it first")
        path = save_bone_map(bpy.path.abspath(s.bone_map_path), mapping)
        return f"Bone map saved to {path}"


class EIGENMOTION_OT_load_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Load a bone map from a JSON preset"""

    bl_idname = "eigenmotion.load_bone_map"
    bl_label = "Load Bone Map"

    def edit(self, s):
        if not s.bone_map_path:
            raise InputError("Choose a bone map file first")
        fill_map(s, load_bone_map(bpy.path.abspath(s.bone_map_path)))
        return f"Bone map loaded ({len(s.bone_map)} bones)"


CLASSES = (EIGENMOTION_OT_fill_bone_map, EIGENMOTION_OT_save_bone_map,
           EIGENMOTION_OT_load_bone_map)
