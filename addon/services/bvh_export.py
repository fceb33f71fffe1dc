"""Export a keyed armature's animation as BVH: Y up, world metres (other tools' convention).

Blender's own exporter writes armature space as it is (Z up, in the
armature's units: a glTF rig comes out at 1/100 scale, and Blender's own
importer with its defaults brings it back turned 90°). So the world turn and
position of every bone are read here, frame by frame, and written by
:func:`...core.transfer.bvh_write.bvh_text`. The skeleton written is the
character's hips and all under them (a BVH file has one root, and only it
travels).
"""

import bpy
import numpy as np

from ...core.errors import InputError
from ...core.rotations import orthonormal
from ...core.safe_write import BVH_FILE, check_output, write_text
from ...core.transfer.avatar_to_character import TARGET_MAPS, detect_target_map, travel_bone
from ...core.transfer.bvh_write import bvh_text
from .keying import armature_named, target_skeleton


def _hips_tree(arm):
    """Bones (parents first) of the bone the travel moves and everything under them.

    That bone (:func:`~...core.transfer.avatar_to_character.travel_bone`: the hips, or
    the bone the hips and the thighs both hang from) is the BVH root, the one joint
    with position channels: a static bone above it (a glTF rig's "Root") would leave
    the travel to a joint that cannot carry it, and a subtree of the hips alone would
    lose legs that hang from "Root". The first bone stands in for rigs no preset maps.
    """
    bones = list(arm.data.bones)
    try:
        mapping = TARGET_MAPS[detect_target_map({b.name for b in bones})]
    except InputError:
        top = bones[0]
    else:
        skeleton = target_skeleton(arm)[0]
        top = bones[travel_bone(skeleton, skeleton.mapped(mapping))]
    tree = [top]
    for bone in tree:
        tree.extend(bone.children)
    return tree


def _frames(arm, bones, start, end):
    """(turns (T, n, 3, 3), root positions (T, 3)) in world axes, metres, frame by frame."""
    world = np.array(arm.matrix_world)
    m3 = world[:3, :3]
    scale = float(np.cbrt(abs(np.linalg.det(m3)))) or 1.0
    r = m3 / scale
    rest = orthonormal([np.array(b.matrix_local)[:3, :3] for b in bones])
    scene = bpy.context.scene
    current = scene.frame_current
    turns, roots = [], []
    try:
        for f in range(start, end + 1):
            scene.frame_set(f)
            pose = np.array([np.array(arm.pose.bones[b.name].matrix) for b in bones])
            posed = orthonormal(pose[:, :3, :3])
            turns.append(np.einsum("ij,njk,nlk,ml->nim", r, posed, rest, r))
            roots.append(world[:3, :3] @ pose[0, :3, 3] + world[:3, 3])
    finally:
        scene.frame_set(current)
    return np.array(turns), np.array(roots)


def export_bvh(armature, path, frame_start=None, frame_end=None, y_up=True):
    """Write ``armature``'s current animation to ``path`` as BVH; returns the path.

    The frame range defaults to the scene's; ``y_up=False`` keeps Blender's Z-up
    axes (still in world metres). Raises :class:`InputError` for a missing
    armature, an unanimated one, or an unwritable path.
    """
    arm = armature_named(armature)
    ad = arm.animation_data
    if ad is None or (ad.action is None and not len(ad.nla_tracks)):
        raise InputError(f"armature {arm.name!r} has no animation to export")
    path = check_output(bpy.path.abspath(str(path)), "the BVH file", BVH_FILE,
                        [("opened .blend file", bpy.data.filepath)])
    scene = bpy.context.scene
    start = scene.frame_start if frame_start is None else frame_start
    end = scene.frame_end if frame_end is None else frame_end
    bones = _hips_tree(arm)
    index = {b.name: i for i, b in enumerate(bones)}
    world = np.array(arm.matrix_world)
    heads = np.array([world[:3, :3] @ np.array(b.head_local) + world[:3, 3] for b in bones])
    tails = np.array([world[:3, :3] @ np.array(b.tail_local) + world[:3, 3] for b in bones])
    turns, roots = _frames(arm, bones, start, end)
    text = bvh_text([b.name for b in bones],
                    [index[b.parent.name] if b.parent is not None and b is not bones[0] else -1
                     for b in bones],
                    heads, turns, roots, scene.render.fps / scene.render.fps_base, ends=tails,
                    y_up=y_up)
    write_text(path, text)
    return path
