"""Bone-map editing: fill from a preset, save to and load from JSON presets."""

import bpy

from ...core.errors import InputError
from ...core.transfer.avatar_to_character import TARGET_MAPS, detect_target_map, load_bone_map, save_bone_map
from .operator_base import ReportingOperator


def settings_map(bone_map):
    """The panel's bone map (``scene.eigenmotion.bone_map``) as a dict (avatar → character
    bone), or None if empty."""
    pairs = {p.avatar: p.target for p in bone_map.pairs if p.target}
    return pairs or None


def fill_map(bone_map, mapping):
    bone_map.pairs.clear()
    for avatar, target in mapping.items():
        pair = bone_map.pairs.add()
        pair.avatar, pair.target = avatar, target


def _preset_file(bone_map):
    """The bone map's JSON preset file, absolute."""
    if not bone_map.path:
        raise InputError("Choose a bone map file first")
    return bpy.path.abspath(bone_map.path)


class _BoneMapOperator(ReportingOperator):
    """Edits the scene's bone map: ``edit(bone_map, character)`` returns the message."""

    def run(self, context):
        settings = context.scene.eigenmotion
        return self.edit(settings.bone_map, settings.capture.target)


class EIGENMOTION_OT_fill_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Fill the bone map from the chosen preset (or the one that fits the character)"""

    bl_idname = "eigenmotion.fill_bone_map"
    bl_label = "Fill Bone Map"

    def edit(self, m, character):
        key = m.preset
        if key == "AUTO":
            if character is None:
                raise InputError("Choose the character armature to detect its bone map")
            key = detect_target_map(b.name for b in character.data.bones)
        fill_map(m, TARGET_MAPS[key])
        return f"Bone map filled from the {key} preset ({len(m.pairs)} bones)"


class EIGENMOTION_OT_save_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Save the bone map as a JSON preset"""

    bl_idname = "eigenmotion.save_bone_map"
    bl_label = "Save Bone Map"

    def edit(self, m, character):
        path = _preset_file(m)
        mapping = settings_map(m)
        if mapping is None:
            raise InputError("The bone map is empty: fill it first")
        path = save_bone_map(path, mapping)
        return f"Bone map saved to {path}"


class EIGENMOTION_OT_load_bone_map(_BoneMapOperator, bpy.types.Operator):
    """Load a bone map from a JSON preset"""

    bl_idname = "eigenmotion.load_bone_map"
    bl_label = "Load Bone Map"

    def edit(self, m, character):
        fill_map(m, load_bone_map(_preset_file(m)))
        return f"Bone map loaded ({len(m.pairs)} bones)"


CLASSES = (EIGENMOTION_OT_fill_bone_map, EIGENMOTION_OT_save_bone_map,
           EIGENMOTION_OT_load_bone_map)
