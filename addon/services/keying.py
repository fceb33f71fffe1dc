"""Key a captured (or any avatar) motion onto the user's armature.

The numbers come from :mod:`..core.transfer.avatar_to_character`; this module reads the
armature's rest pose and writes one action of rotation (and hips location)
keys, replacing the previous capture result on that armature.
"""

import bpy
import numpy as np

from ...core.errors import InputError
from ...core.rotations import local_quaternions, orthonormal
from ...core.transfer.avatar_to_character import (
    TARGET_MAPS,
    TargetSkeleton,
    detect_target_map,
    transfer,
    travel_bone,
)
from . import rigify_controls
from .action_api import assign_action, new_fcurve_maker, set_keys

CAPTURE_ACTION = "EM_capture"


SOLE_BAND = 0.015   # metres: the skin within this of a foot bone's lowest point is its sole
SOLE_POINTS = 64    # points kept per foot bone


def _deformed_meshes(arm):
    return [o for o in bpy.data.objects if o.type == "MESH" and len(o.data.vertices)
            and any(m.type == "ARMATURE" and m.object == arm for m in o.modifiers)]


def sole_points(arm, bone_names, order=None):
    """((bone index, rest points (k, 3)), ...): the lowest skin each of ``bone_names`` moves
    (vertices weighted at least 0.5 to it, within :data:`SOLE_BAND` of its lowest), world.
    Indices are into ``order`` (bone name → index; default the armature's own order)."""
    if order is None:
        order = {b.name: i for i, b in enumerate(arm.data.bones)}
    found = {}
    for obj in _deformed_meshes(arm):
        groups = {g.index: g.name for g in obj.vertex_groups if g.name in bone_names}
        if not groups:
            continue
        world = np.array(obj.matrix_world)
        co = np.empty(len(obj.data.vertices) * 3)
        obj.data.vertices.foreach_get("co", co)
        co = co.reshape(-1, 3) @ world[:3, :3].T + world[:3, 3]
        for v in obj.data.vertices:
            for g in v.groups:
                if g.group in groups and g.weight >= 0.5:
                    found.setdefault(groups[g.group], []).append(co[v.index])
    out = []
    for name, points in found.items():
        points = np.array(points)
        low = points[points[:, 2] <= points[:, 2].min() + SOLE_BAND]
        keep = np.linspace(0, len(low) - 1, min(len(low), SOLE_POINTS)).astype(int)
        out.append((order[name], low[keep]))
    return tuple(sorted(out, key=lambda item: item[0]))


def armature_named(name):
    """The armature object called ``name``; the error lists the file's armatures."""
    obj = bpy.data.objects.get(name) if isinstance(name, str) else name
    if obj is not None and obj.type == "ARMATURE":
        return obj
    names = sorted(o.name for o in bpy.data.objects if o.type == "ARMATURE")
    has = f"its armatures are {', '.join(map(repr, names))}" if names else "it has no armature"
    raise InputError(f"{name!r} is not an armature object in this file; {has}")


def _copied_by(arm):
    """{bone: the deform bone that copies its whole transform}: a bone parented to such a
    bone moves with that deform bone. Rigify's deform bones copy its ``ORG-`` bones, and
    its thighs hang from ``ORG-spine``: without this the legs would not travel with the
    hips in the skeleton keying works on (a Rigify character's soles 8 cm under the floor)."""
    out = {}
    for pb in arm.pose.bones:
        if not arm.data.bones[pb.name].use_deform:
            continue
        for c in pb.constraints:
            if (c.type == "COPY_TRANSFORMS" and c.target == arm and c.subtarget
                    and c.influence == 1.0 and not c.mute):
                out.setdefault(c.subtarget, pb.name)
    return out


def _parent_first(bones, moves_as):
    """``bones`` reordered so that each comes after the bone it moves with: its parent, or
    the deform bone that copies its parent whole (``moves_as``), which Blender's own order
    (parents first) can put after it (Rigify's ``ORG-f_index.02.L`` hangs from
    ``ORG-f_index.01.L``, which ``DEF-f_index.01.L``, listed later, copies). Otherwise in
    Blender's order."""
    by_name = {b.name: b for b in bones}
    placed, out = set(), []
    for bone in bones:
        chain, name = [], bone.name
        while name is not None and name not in placed:
            if name in chain:
                raise InputError(f"bone {name!r} moves with a bone that hangs from it "
                                 f"(through copy-transforms constraints): it cannot be keyed")
            chain.append(name)
            parent = by_name[name].parent
            name = moves_as.get(parent.name, parent.name) if parent else None
        for name in reversed(chain):
            placed.add(name)
            out.append(by_name[name])
    return out


def target_skeleton(arm, mapping=None):
    """(TargetSkeleton, world rotation Q (3, 3), world scale) of an armature's rest pose;
    with a bone ``mapping``, the soles of its mapped feet and toes from the skin."""
    if arm is None or arm.type != "ARMATURE":
        raise InputError(f"{getattr(arm, 'name', arm)!r} is not an armature")
    world = np.array(arm.matrix_world)
    m3 = world[:3, :3]
    scale = float(np.cbrt(abs(np.linalg.det(m3)))) or 1.0
    moves_as = _copied_by(arm)
    bones = _parent_first(list(arm.data.bones), moves_as)
    order = {b.name: i for i, b in enumerate(bones)}
    heads = np.array([world[:3, :3] @ np.array(b.head_local) + world[:3, 3] for b in bones])
    parents = tuple(order[moves_as.get(b.parent.name, b.parent.name)] if b.parent else -1
                    for b in bones)
    feet = {mapping[k] for k in ("Foot.L", "Foot.R", "Toes.L", "Toes.R") if k in (mapping or {})}
    soles = sole_points(arm, feet, order) if feet else ()
    return (TargetSkeleton(tuple(b.name for b in bones), parents, heads, soles), m3 / scale,
            scale)


def key_motion_on(arm, deltas, root, mapping=None, action_name=CAPTURE_ACTION, frame_start=1,
                  facing=None, floor=None, target=None):
    """Retarget an avatar motion onto ``arm`` and key it as ``action_name`` (replaced if present).

    ``facing`` (radians, world, one or per frame) turns the character and
    ``floor`` (T, 2) is the hips' world floor offset from rest per frame, see
    :func:`..core.transfer.avatar_to_character.transfer`. ``target`` is
    :func:`target_skeleton` of ``arm`` with this mapping, when the caller has it
    (its soles are read from the skin, once).

    Returns
    -------
    (action, bone map name or "custom")
    """
    if mapping is None:
        key = detect_target_map(b.name for b in arm.data.bones)
        mapping = TARGET_MAPS[key]
    else:
        key = "custom"
    skeleton, q, scale = target or target_skeleton(arm, mapping)
    rot_w, hips_w = transfer(deltas, root, skeleton, mapping, facing=facing, floor=floor)
    rest = orthonormal([np.array(b.matrix_local)[:3, :3] for b in arm.data.bones])
    rot_a = np.einsum("ij,tbjk,kl->tbil", q.T, rot_w, q)   # world → armature axes
    offset_a = hips_w @ q / scale          # world offset → armature axes and units
    old = bpy.data.actions.get(action_name)
    if old is not None:
        bpy.data.actions.remove(old)
    action = bpy.data.actions.new(action_name)
    slot, new_fcurve = new_fcurve_maker(action, arm)
    frames = np.arange(frame_start, frame_start + deltas.shape[0], dtype=np.float64)
    if rigify_controls.is_rigify(arm) and key == "rigify":
        # Rigify's deform bones follow its controls: key those, or nothing moves.
        channels = rigify_controls.control_channels(arm, rot_a, offset_a, skeleton.names, rest)
        key = "rigify (controls)"
    else:
        channels = _bone_channels(arm, skeleton, mapping, rot_a, rest, offset_a)
    for bone, path, values in channels:
        for c in range(values.shape[1]):
            set_keys(new_fcurve, f'pose.bones["{bone}"].{path}', c, bone, frames, values[:, c])
    action.use_fake_user = True
    assign_action(arm, action, slot)
    return action, key


def _bone_channels(arm, skeleton, mapping, rot_a, rest, offset_a):
    """(bone, property, values (T, k)) of the mapped bones: their quaternions, and the
    location of the bone the travel moves (the hips, or what hips and legs hang from)."""
    keyed = set(mapping.values())
    # What each bone will actually do: its own rotation if keyed, else its parent's
    # (an unkeyed bone keeps its rest pose relative to the parent; a root stays put).
    actual = np.empty_like(rot_a)
    for i, bone in enumerate(arm.data.bones):
        p = skeleton.parents[i]
        if bone.name in keyed:
            actual[:, i] = rot_a[:, i]
        else:
            actual[:, i] = actual[:, p] if p >= 0 else np.eye(3)
    channels = []
    for i, bone in enumerate(arm.data.bones):
        if bone.name not in keyed:
            continue
        p = skeleton.parents[i]
        local = local_quaternions(rot_a[:, i], actual[:, p] if p >= 0 else None, rest[i])
        arm.pose.bones[bone.name].rotation_mode = "QUATERNION"
        channels.append((bone.name, "rotation_quaternion", local))
    travel = travel_bone(skeleton, skeleton.mapped(mapping))
    channels.append((skeleton.names[travel], "location", offset_a @ rest[travel]))
    return channels


def check_uniform_scale(arm):
    """Refuse an armature whose object scale differs between axes: keyed rotations and a
    hips path in such a space shear the character (feet far under the floor)."""
    m3 = np.array(arm.matrix_world)[:3, :3]
    scale = np.linalg.norm(m3, axis=0)
    if np.linalg.det(m3) < 0:
        raise InputError(f"armature {arm.name!r} is mirrored (a negative scale): keyed, its left "
                         "and right would swap; make its scale positive and apply it first")
    if scale.max() - scale.min() > 1e-4 * scale.max():
        raise InputError(f"armature {arm.name!r} is scaled unevenly ({', '.join(f'{v:g}' for v in scale)}): "
                         "apply its scale (Object › Apply › Scale) or make it uniform first")
