"""Key a captured (or any avatar) motion onto the user's armature.

The numbers come from :mod:`..core.transfer.avatar_to_character`; this module reads the
armature's rest pose and writes one action of rotation (and hips location)
keys, replacing the previous capture result on that armature.
"""

import bpy
import numpy as np

from ...core.errors import InputError
from ...core.rotations import local_quaternions
from ...core.transfer.avatar_to_character import TARGET_MAPS, TargetSkeleton, detect_target_map, transfer
from .action_api import assign_action, new_fcurve_maker, set_keys

CAPTURE_ACTION = "EM_capture"


def target_skeleton(arm):
    """(TargetSkeleton, world rotation Q (3, 3), world scale) of an armature's rest pose."""
    if arm is None or arm.type != "ARMATURE":
        raise InputError(f"{getattr(arm, 'name', arm)!r} is not an armature")
    world = np.array(arm.matrix_world)
    m3 = world[:3, :3]
    scale = float(np.cbrt(abs(np.linalg.det(m3)))) or 1.0
    bones = list(arm.data.bones)
    order = {b.name: i for i, b in enumerate(bones)}
    heads = np.array([world[:3, :3] @ np.array(b.head_local) + world[:3, 3] for b in bones])
    parents = tuple(order[b.parent.name] if b.parent else -1 for b in bones)
    return TargetSkeleton(tuple(b.name for b in bones), parents, heads), m3 / scale, scale


def key_motion_on(arm, deltas, root, mapping=None, action_name=CAPTURE_ACTION, frame_start=1,
                  facing=None):
    """Retarget an avatar motion onto ``arm`` and key it as ``action_name`` (replaced if present).

    ``facing`` (radians, world) turns the character, see
    :func:`..core.transfer.avatar_to_character.transfer`.

    Returns
    -------
    (action, bone map name or "custom")
    """
    skeleton, q, scale = target_skeleton(arm)
    if mapping is None:
        key = detect_target_map(skeleton.names)
        mapping = TARGET_MAPS[key]
    else:
        key = "custom"
    rot_w, hips_w = transfer(deltas, root, skeleton, mapping, facing=facing)
    rest = []
    for b in arm.data.bones:
        r = np.array(b.matrix_local)[:3, :3]
        u, _, vt = np.linalg.svd(r)
        rest.append(u @ vt)  # drop any scale in the rest matrix
    rest = np.array(rest)
    rot_a = np.einsum("ij,tbjk,kl->tbil", q.T, rot_w, q)   # world → armature axes
    old = bpy.data.actions.get(action_name)
    if old is not None:
        bpy.data.actions.remove(old)
    action = bpy.data.actions.new(action_name)
    slot, new_fcurve = new_fcurve_maker(action, arm)
    frames = np.arange(frame_start, frame_start + deltas.shape[0], dtype=np.float64)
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
    for i, bone in enumerate(arm.data.bones):
        if bone.name not in keyed:
            continue
        p = skeleton.parents[i]
        local = local_quaternions(rot_a[:, i], actual[:, p] if p >= 0 else None, rest[i])
        arm.pose.bones[bone.name].rotation_mode = "QUATERNION"
        path = f'pose.bones["{bone.name}"].rotation_quaternion'
        for c in range(4):
            set_keys(new_fcurve, path, c, bone.name, frames, local[:, c])
    hips = mapping["Hips"]
    offset_a = hips_w @ q / scale          # world offset → armature axes and units
    loc = offset_a @ rest[skeleton.names.index(hips)]
    for c in range(3):
        set_keys(new_fcurve, f'pose.bones["{hips}"].location', c, hips, frames, loc[:, c])
    action.use_fake_user = True
    assign_action(arm, action, slot)
    return action, key


def facing_for_camera(arm, camera, azimuth_deg):
    """World front angle that puts ``camera`` at ``azimuth_deg`` around the character.

    Azimuth 0 is in front of the character, positive towards its left, as the
    ring cameras are placed around the avatar.
    """
    skeleton, _, _ = target_skeleton(arm)
    centre = skeleton.heads.mean(axis=0)
    to_cam = np.array(camera.matrix_world.translation) - centre
    # The camera's bearing is the front's bearing plus the azimuth.
    return float(np.arctan2(to_cam[1], to_cam[0]) - np.radians(azimuth_deg))
