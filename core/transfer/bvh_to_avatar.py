"""Retarget joint positions from another skeleton (BVH mocap) onto the avatar.

Mocap skeletons differ in names, proportions, rest poses and twist
conventions; silhouettes depend only on where the limbs point. So the
retarget works on *joint positions*: a bone map names, for each landmark
(pelvis, neck, shoulders, elbows, knees…), the source joint that sits there;
every avatar bone is then swung, in hierarchy order, onto the direction
between its two landmarks (minimal rotation: twist follows the parent), the
hips take their frame from the hip joints and the spine, the whole motion is
turned to face −y and scaled by leg length. Rest-pose differences vanish
because only posed positions are used.
"""

import numpy as np

from ..avatar import rig
from ..errors import InputError
from ..rotations import rotation_between, unit, yaw_rotation

__all__ = ["BONE_MAPS", "detect_bone_map", "retarget_positions", "required_joints"]

_SIDES = ("shoulder", "arm", "elbow", "wrist", "hip", "knee", "ankle", "toe")


def _sided(left, right):
    return {f"{k}_l": v for k, v in left.items()} | {f"{k}_r": v for k, v in right.items()}


def _preset(pelvis, neck, head, fmt, names):
    """A bone map: landmark → source joint name; ``fmt`` turns (side, name) into a joint name."""
    out = {"pelvis": pelvis, "neck": neck, "head": head}
    for landmark, name in zip(_SIDES, names):
        out[f"{landmark}_l"] = fmt("L", name)
        out[f"{landmark}_r"] = fmt("R", name)
    return out


BONE_MAPS = {
    "eigenmotion": _preset("Hips", "Neck", "Head", lambda s, n: f"{n}.{s}",
                           ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg",
                            "Foot", "Toes")),
    "bandai_namco": _preset("Hips", "Neck", "Head", lambda s, n: f"{n}_{s}",
                            ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg",
                             "Foot", "Toes")),
    "mixamo_lafan": _preset("Hips", "Neck", "Head",
                            lambda s, n: ("Left" if s == "L" else "Right") + n,
                            ("Shoulder", "Arm", "ForeArm", "Hand", "UpLeg", "Leg", "Foot", "Toe")),
    "seed_soma": _preset("Hips", "Neck1", "Head",
                         lambda s, n: ("Left" if s == "L" else "Right") + n,
                         ("Shoulder", "Arm", "ForeArm", "Hand", "Leg", "Shin", "Foot", "ToeBase")),
    "cc_base": _preset("CC_Base_Pelvis", "CC_Base_NeckTwist01", "CC_Base_Head",
                       lambda s, n: f"CC_Base_{s}_{n}",
                       ("Clavicle", "Upperarm", "Forearm", "Hand", "Thigh", "Calf", "Foot",
                        "ToeBase")),
}
# Mixamo files usually prefix every joint with "mixamorig:".
BONE_MAPS["mixamo"] = {k: f"mixamorig:{v}" for k, v in BONE_MAPS["mixamo_lafan"].items()}

# Avatar bone → (landmark at its head, landmark at its tail); None: follow the parent.
_TARGETS = {
    "Spine": ("pelvis", "neck"), "Chest": ("pelvis", "neck"), "UpperChest": ("pelvis", "neck"),
    "Neck": ("neck", "head"), "Head": None,
    **{f"Shoulder.{s}": (f"shoulder_{x}", f"arm_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"UpperArm.{s}": (f"arm_{x}", f"elbow_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"LowerArm.{s}": (f"elbow_{x}", f"wrist_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"Hand.{s}": None for s in "LR"},
    **{f"UpperLeg.{s}": (f"hip_{x}", f"knee_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"LowerLeg.{s}": (f"knee_{x}", f"ankle_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"Foot.{s}": (f"ankle_{x}", f"toe_{x}") for s, x in (("L", "l"), ("R", "r"))},
    **{f"Toes.{s}": None for s in "LR"},
}


def required_joints(bone_map):
    """Source joint names a bone map needs."""
    return sorted(set(bone_map.values()))


def detect_bone_map(joint_names):
    """The preset whose joints all exist in ``joint_names``.

    Raises
    ------
    InputError
        No preset fits; the message lists the best preset's missing joints.
    """
    names = set(joint_names)
    scored = sorted(((len(set(m.values()) - names), key) for key, m in BONE_MAPS.items()))
    missing, key = scored[0]
    if missing:
        lacking = sorted(set(BONE_MAPS[key].values()) - names)
        if missing == len(set(BONE_MAPS[key].values())):
            raise InputError("the skeleton maps to no avatar bone (no known joint names; "
                             f"joints: {', '.join(sorted(names)[:8])}…)")
        raise InputError(f"the skeleton is closest to the {key!r} bone map but lacks joints: "
                         f"{', '.join(lacking)}")
    return key


def retarget_positions(joints, bone_map, fps, out_fps=30.0):
    """Avatar bone rotations and root path from source joint positions.

    Parameters
    ----------
    joints : dict of str to ndarray of float, shape (T, 3)
        World positions (z up, any unit) of at least the bone map's joints.
    bone_map : dict
        Landmark → joint name (one of :data:`BONE_MAPS` or a custom one).
    fps : float
        Frame rate of ``joints``.
    out_fps : float
        Frame rate of the result (the library's 30 fps by default).

    Returns
    -------
    deltas : ndarray, shape (T', n_bones, 3, 3)
    root : ndarray, shape (T', 3)
        As :class:`~.motion_library.MotionClip`, standing on the floor, facing −y
        at its first frame.
    """
    missing = [j for j in required_joints(bone_map) if j not in joints]
    if missing:
        raise InputError(f"joint positions missing for: {', '.join(missing)}")
    lm = {k: np.asarray(joints[v], dtype=np.float64) for k, v in bone_map.items()}
    n = lm["pelvis"].shape[0]
    if n < 2 or not all(np.isfinite(p).all() and p.shape == (n, 3) for p in lm.values()):
        raise InputError("joint positions must be finite arrays of shape (T, 3) with T >= 2")
    # Resample in time to out_fps.
    t_out = np.arange(0.0, (n - 1) / fps + 1e-9, 1.0 / out_fps)
    t_in = np.arange(n) / fps
    lm = {k: np.stack([np.interp(t_out, t_in, p[:, i]) for i in range(3)], axis=1)
          for k, p in lm.items()}

    # Face -y at the first frame: yaw the whole motion about z.
    left = lm["hip_l"] - lm["hip_r"]
    yaw = np.arctan2(left[0, 1], left[0, 0])
    turn = yaw_rotation(-yaw)
    lm = {k: p @ turn.T for k, p in lm.items()}

    heads, tails = rig.rest_arrays()
    rest_dir = unit(tails - heads)
    T = t_out.size
    deltas = np.empty((T, len(rig.BONES), 3, 3))
    # Hips frame: x from the right hip to the left one, z up the spine.
    up = unit(lm["neck"] - lm["pelvis"])
    x_axis = unit(lm["hip_l"] - lm["hip_r"])
    x_axis = unit(x_axis - np.einsum("ti,ti->t", x_axis, up)[:, None] * up)
    deltas[:, 0] = np.stack([x_axis, np.cross(up, x_axis), up], axis=2)
    for i, bone in enumerate(rig.BONES[1:], start=1):
        parent = deltas[:, rig.bone_index(bone.parent)]
        target = _TARGETS[bone.name]
        if target is None:
            deltas[:, i] = parent
            continue
        want = unit(lm[target[1]] - lm[target[0]])
        now = np.einsum("tij,j->ti", parent, rest_dir[i])
        deltas[:, i] = rotation_between(now, want) @ parent

    # Scale by leg length; the hips' head sits 2 cm above the hip joints' midpoint.
    src_leg = np.mean([np.linalg.norm(lm[f"hip_{x}"][0] - lm[f"knee_{x}"][0]) +
                       np.linalg.norm(lm[f"knee_{x}"][0] - lm[f"ankle_{x}"][0]) for x in "lr"])
    ours = rig.bone_length("UpperLeg.L") + rig.bone_length("LowerLeg.L")
    if not src_leg > 0:
        raise InputError("the source legs have zero length in the first frame")
    mid = (lm["hip_l"] + lm["hip_r"]) / 2 * (ours / src_leg)
    mid[:, :2] -= mid[0, :2]
    hips_head = mid + np.einsum("tij,j->ti", deltas[:, 0], [0.0, 0.0, 0.02])
    root = hips_head - heads[0]
    # Stand on the floor: one constant shift, so that jumps keep their flight.
    h, tl = rig.forward_kinematics(deltas, root)
    pts, radii = rig.probe_points(deltas, h, tl)
    root[:, 2] -= (pts[..., 2] - radii).min()
    return deltas, root
