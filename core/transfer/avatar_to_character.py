"""Motion of the avatar → any humanoid armature (the user's character).

Rigs differ in names, proportions, rest poses (T or A), bone rolls and even
bone tails (glTF imports give every bone a token tail). So only *joint
positions* of the target's rest pose are used: every mapped target bone is
swung, in hierarchy order, from its rest direction (its joint towards the
next mapped joint) onto the direction the avatar's bone has in each frame;
twist follows the parent, the hips copy the avatar's hips rotation, the root
path is scaled by leg length. A bone map says which target bone plays which
avatar bone; presets cover common conventions and are detected from names.
"""

from dataclasses import dataclass

import numpy as np

from ..avatar import rig
from ..errors import InputError
from ..rotations import rotation_between, unit, yaw_rotation
from .foot_lock import lock_stance_feet, stances

__all__ = ["TARGET_MAPS", "TargetSkeleton", "detect_target_map", "transfer", "target_joints", "soles_of",
           "travel_bone",
           "save_bone_map",
           "load_bone_map"]

_SPINE = ("Hips", "Spine", "Chest", "UpperChest", "Neck", "Head")
_LIMBS = ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes")
# Avatar bone → the avatar bone whose head its direction points at.
_NEXT = {"Hips": "Spine", "Spine": "Chest", "Chest": "UpperChest", "UpperChest": "Neck",
         "Neck": "Head", "Shoulder": "UpperArm", "UpperArm": "LowerArm", "LowerArm": "Hand",
         "UpperLeg": "LowerLeg", "LowerLeg": "Foot", "Foot": "Toes"}


def _sided(names):
    """{avatar limb bone: target name} for both sides from a function of (side, limb)."""
    out = {}
    for side in "LR":
        for limb in _LIMBS:
            name = names(side, limb)
            if name:
                out[f"{limb}.{side}"] = name
    return out


def _lr(side, left, right):
    return left if side == "L" else right


TARGET_MAPS = {
    "eigenmotion": {**{b: b for b in _SPINE}, **_sided(lambda s, n: f"{n}.{s}")},
    "unity_quaternius": {"Hips": "Hips", "Spine": "Abdomen", "Chest": "Torso",
                         "UpperChest": "Chest", "Neck": "Neck", "Head": "Head",
                         **_sided(lambda s, n: f"{n}.{s}" if n != "Toes" else None)},
    "mixamo": {"Hips": "mixamorig:Hips", "Spine": "mixamorig:Spine", "Chest": "mixamorig:Spine1",
               "UpperChest": "mixamorig:Spine2", "Neck": "mixamorig:Neck", "Head": "mixamorig:Head",
               **_sided(lambda s, n: "mixamorig:" + _lr(s, "Left", "Right") + {
                   "Shoulder": "Shoulder", "UpperArm": "Arm", "LowerArm": "ForeArm", "Hand": "Hand",
                   "UpperLeg": "UpLeg", "LowerLeg": "Leg", "Foot": "Foot", "Toes": "ToeBase"}[n])},
    "bvh_cmu": {"Hips": "Hips", "Spine": "Spine", "Chest": "Spine1", "UpperChest": "Spine2",
                "Neck": "Neck", "Head": "Head",
                **_sided(lambda s, n: _lr(s, "Left", "Right") + {
                    "Shoulder": "Shoulder", "UpperArm": "Arm", "LowerArm": "ForeArm",
                    "Hand": "Hand", "UpperLeg": "UpLeg", "LowerLeg": "Leg", "Foot": "Foot",
                    "Toes": "ToeBase"}[n])},
    "rigify": {"Hips": "DEF-spine", "Spine": "DEF-spine.001", "Chest": "DEF-spine.002",
               "UpperChest": "DEF-spine.003", "Neck": "DEF-spine.004", "Head": "DEF-spine.006",
               **_sided(lambda s, n: {"Shoulder": "DEF-shoulder", "UpperArm": "DEF-upper_arm",
                                      "LowerArm": "DEF-forearm", "Hand": "DEF-hand",
                                      "UpperLeg": "DEF-thigh", "LowerLeg": "DEF-shin",
                                      "Foot": "DEF-foot", "Toes": "DEF-toe"}[n] + f".{s}")},
    "cesium_man": {"Hips": "Skeleton_torso_joint_1", "Chest": "Skeleton_torso_joint_2",
                   "UpperChest": "torso_joint_3", "Neck": "Skeleton_neck_joint_1",
                   "Head": "Skeleton_neck_joint_2",
                   **_sided(lambda s, n: {
                       ("L", "UpperArm"): "Skeleton_arm_joint_L__4_",
                       ("L", "LowerArm"): "Skeleton_arm_joint_L__3_",
                       ("L", "Hand"): "Skeleton_arm_joint_L__2_",
                       ("R", "UpperArm"): "Skeleton_arm_joint_R",
                       ("R", "LowerArm"): "Skeleton_arm_joint_R__2_",
                       ("R", "Hand"): "Skeleton_arm_joint_R__3_",
                   }.get((s, n)) or ({"UpperLeg": "leg_joint_{}_1", "LowerLeg": "leg_joint_{}_2",
                                      "Foot": "leg_joint_{}_3", "Toes": "leg_joint_{}_5"}
                                     .get(n, "").format(s) or None))},
}
# A BVH/CMU rig exported with "mixamorig:"-less names but "LeftToe" toes.
TARGET_MAPS["bvh_lafan"] = {**TARGET_MAPS["bvh_cmu"],
                            "Toes.L": "LeftToe", "Toes.R": "RightToe"}
_REQUIRED = ("Hips", "UpperArm.L", "UpperArm.R", "LowerArm.L", "LowerArm.R", "UpperLeg.L",
             "UpperLeg.R", "LowerLeg.L", "LowerLeg.R")


@dataclass(frozen=True)
class TargetSkeleton:
    """A target armature's rest pose in world space.

    Attributes
    ----------
    names : tuple of str
        Bone names, parents before children.
    parents : tuple of int
        Index of each bone's parent, -1 for roots.
    heads : ndarray, shape (n, 3)
        Rest joint positions (world).
    soles : tuple of (int, ndarray (k, 3))
        For each foot and toe bone with skin, the lowest rest points of the mesh it
        moves (world): what touches the floor. Empty: the foot joints stand in.
    """

    names: tuple
    parents: tuple
    heads: np.ndarray
    soles: tuple = ()   # (bone index, rest points (k, 3)): the lowest skin of each foot bone

    def __post_init__(self):
        # Joints are posed parent before child (target_joints fills them in index order).
        late = [n for i, (n, p) in enumerate(zip(self.names, self.parents)) if p >= i]
        if late:
            raise InputError(f"bones must come after their parents; {late[0]!r} does not")

    @property
    def floor_height(self):
        """World height of the floor the character stands on at rest: its lowest sole
        point, else (no skin data) its lowest joint."""
        if self.soles:
            return min(float(points[:, 2].min()) for _, points in self.soles)
        return float(self.heads[:, 2].min())

    def mapped(self, mapping):
        """{avatar bone: index of its target bone} for the bones ``mapping`` finds here."""
        index = {n: i for i, n in enumerate(self.names)}
        return {a: index[t] for a, t in mapping.items() if t in index}


def detect_target_map(bone_names):
    """Name of the preset that maps the most avatar bones onto ``bone_names``.

    Raises
    ------
    InputError
        No preset maps the hips, arms and legs.
    """
    names = set(bone_names)
    best, score = None, -1
    for key, mapping in TARGET_MAPS.items():
        found = sum(v in names for v in mapping.values())
        if all(mapping.get(b) in names for b in _REQUIRED) and found > score:
            best, score = key, found
    if best is None:
        raise InputError("the armature has no mappable bones: none of the bone maps "
                         f"({', '.join(TARGET_MAPS)}) finds its hips, arms and legs")
    return best


def transfer(deltas, root, target, mapping, facing=None, floor=None, lock_feet=True):
    """World-space rotations of the target's bones, and its hips offset, per frame.

    Parameters
    ----------
    deltas, root : ndarray
        Avatar motion, as :class:`~.motion_library.MotionClip`.
    target : TargetSkeleton
    mapping : dict
        Avatar bone → target bone name (a :data:`TARGET_MAPS` preset or a custom map).
    facing : float or ndarray of shape (T,), optional
        World angle (radians, from +x towards +y) the character's front should
        have, per frame or for the whole motion; None keeps the target's own
        rest facing.
    floor : ndarray, shape (T, 2), optional
        World floor offset (metres) of the hips from their rest position, per
        frame: the performer's path (:class:`~.timeline.Performance`). It
        replaces the avatar root's horizontal travel, which is then neither
        turned nor scaled; the height still comes from the avatar.
    lock_feet : bool, default True
        Pin each foot where it bears weight (:mod:`.foot_lock`).

    Returns
    -------
    rotations : ndarray, shape (T, n_target_bones, 3, 3)
        World-delta rotation of every target bone (identity where unmapped and
        its parent is unposed).
    travel_offset : ndarray, shape (T, 3)
        World translation of the bone the travel moves (:func:`travel_bone`: the hips,
        or what the hips and legs hang from) from its rest position.
    """
    mapped = target.mapped(mapping)
    missing = [b for b in _REQUIRED if b not in mapped]
    if missing:
        raise InputError(f"the bone map finds no target bone for {', '.join(missing)}")
    T = deltas.shape[0]
    heads, tails = rig.forward_kinematics(deltas, root)
    # Turn the avatar (left = +x) to the target's facing, read off its hips.
    left = target.heads[mapped["UpperLeg.L"]] - target.heads[mapped["UpperLeg.R"]]
    yaw = np.arctan2(left[1], left[0])
    turn = yaw_rotation(yaw)
    by_target = {i: a for a, i in mapped.items()}
    rot = np.broadcast_to(np.eye(3), (T, len(target.names), 3, 3)).copy()
    for i in range(len(target.names)):
        p = target.parents[i]
        parent = rot[:, p] if p >= 0 else np.broadcast_to(np.eye(3), (T, 3, 3))
        avatar = by_target.get(i)
        if avatar is None:
            rot[:, i] = parent
            continue
        a_i = rig.bone_index(avatar)
        nxt = _NEXT.get(avatar.split(".")[0])
        side = "." + avatar.split(".")[1] if "." in avatar else ""
        nxt_name = nxt + (side if nxt not in _SPINE else "") if nxt else None
        if avatar == "Hips" or nxt_name is None or nxt_name not in mapped:
            # No joint to aim at (hips, hands, head, a foot without toes): copy the
            # avatar bone's change of orientation, so a flat foot stays flat.
            rot[:, i] = turn @ deltas[:, a_i] @ turn.T
            continue
        rest_dir = unit(target.heads[mapped[nxt_name]] - target.heads[i])
        want = unit((tails[:, a_i] - heads[:, a_i]) @ turn.T)
        now = np.einsum("tij,j->ti", parent, rest_dir)
        rot[:, i] = rotation_between(now, want) @ parent
    # Scale the root path by leg length.
    legs = [np.linalg.norm(target.heads[mapped[f"UpperLeg.{s}"]] - target.heads[mapped[f"LowerLeg.{s}"]])
            for s in "LR"]
    scale = float(np.mean(legs)) / rig.bone_length("UpperLeg.L")
    root = np.asarray(root, dtype=np.float64)
    if floor is not None:
        root = np.concatenate([np.zeros((T, 2)), root[:, 2:]], axis=1)
    offset = (root @ turn.T) * scale
    travel = travel_bone(target, mapped)
    offset[:, 2] += _sole_lift(target, rot, offset, mapped, deltas, heads, tails, scale, travel)
    if facing is not None:
        # Turn the performance, frame by frame, about the vertical through the hips.
        front = yaw - np.pi / 2          # the target's rest front (its -y turned by `turn`)
        spin = np.broadcast_to(yaw_rotation(np.asarray(facing, dtype=np.float64) - front),
                               (T, 3, 3))
        rot = np.einsum("tij,tbjk->tbik", spin, rot)
        offset = np.einsum("tij,tj->ti", spin, offset)
    if floor is not None:
        offset[:, :2] = np.asarray(floor, dtype=np.float64)
    legs = {s: (mapped[f"UpperLeg.{s}"], mapped[f"LowerLeg.{s}"], mapped[f"Foot.{s}"])
            for s in "LR" if f"Foot.{s}" in mapped}
    if lock_feet and legs:
        lock_stance_feet(lambda r: target_joints(target, r, offset, travel), rot,
                         offset, legs, stances(deltas, root), soles_of(target, mapped))
        _inherit(rot, target.parents, set(by_target))
    return rot, offset


def soles_of(target, mapped):
    """``soles_of(side, rot, joints)`` for :func:`.foot_lock.lock_stance_feet`: posed points
    (T, k, 3) of the skin under that foot and its toes, or None without skin data.
    ``mapped``: avatar bone → target bone index."""
    by_bone = dict(target.soles)

    def posed(side, rot, joints):
        bones = [mapped[b] for b in (f"Foot.{side}", f"Toes.{side}") if mapped.get(b) in by_bone]
        if not bones:
            return None
        return np.concatenate([joints[:, b, None, :] + np.einsum(
            "tij,kj->tki", rot[:, b], by_bone[b] - target.heads[b]) for b in bones], axis=1)
    return posed


def _inherit(rot, parents, mapped):
    """Unmapped bones turn with their parents (again, after mapped ones were changed)."""
    for i, p in enumerate(parents):
        if i not in mapped:
            rot[:, i] = rot[:, p] if p >= 0 else np.eye(3)


def _sole_lift(target, rot, offset, mapped, deltas, heads, tails, scale, travel):
    """How far (T,) to raise the target so its soles are where the avatar's are: on the
    floor when the avatar stands, as high as its soles when it jumps.

    The target's soles are the lowest skin of its foot bones posed
    (``target.soles``), so its own foot shape decides, whatever the avatar's is;
    a target without skin data is held by its lowest foot joint.
    """
    joints = target_joints(target, rot, offset, travel)
    pts, radii = rig.probe_points(deltas, heads, tails)
    avatar_soles = (pts[:, :rig.FOOT_PROBES, 2] - radii[:rig.FOOT_PROBES]).min(axis=1)
    posed = [p for p in (soles_of(target, mapped)(s, rot, joints) for s in "LR") if p is not None]
    if posed:
        lowest = np.concatenate(posed, axis=1)[..., 2].min(axis=1)
        rest_lowest = target.floor_height
    else:
        feet = [mapped[b] for b in ("Foot.L", "Foot.R", "Toes.L", "Toes.R") if b in mapped]
        lowest = joints[:, feet, 2].min(axis=1)
        rest_lowest = target.heads[feet, 2].min()
    # The floor is solid: where the avatar's own grounding (on its body, in a fall) leaves a
    # sole a little under it, the target's sole stays on it.
    return rest_lowest + np.maximum(avatar_soles, 0.0) * scale - lowest


def travel_bone(target, mapped):
    """Index of the target bone the performance's travel moves (and capture keys its
    location on): the hips, or, where the legs do not hang from them, the nearest bone
    that the hips and both thighs hang from. Quaternius' Adventurer hangs its thighs
    from ``Root``: moved by its hips, its body walked away and its legs stayed behind
    (its soles 8 cm off the floor, slipping 137 % of the travel)."""
    def chain(i):
        out = []
        while i >= 0:
            out.append(i)
            i = target.parents[i]
        return out

    hips = mapped["Hips"]
    common = chain(hips)
    for leg in (mapped[b] for b in ("UpperLeg.L", "UpperLeg.R") if b in mapped):
        holds = set(chain(leg))
        common = [i for i in common if i in holds]
    return common[0] if common else hips


def target_joints(target, rot, travel_offset, travel):
    """World joint positions (T, n, 3) of the target posed by ``rot``, bone ``travel``
    (:func:`travel_bone`) and all that hangs from it moved by ``travel_offset`` (T, 3)."""
    T = rot.shape[0]
    out = np.empty((T, len(target.names), 3))
    for i in range(len(target.names)):
        p = target.parents[i]
        if p < 0:
            out[:, i] = target.heads[i]
        else:
            out[:, i] = out[:, p] + np.einsum("tij,j->ti", rot[:, p], target.heads[i] - target.heads[p])
        if i == travel:
            out[:, i] += travel_offset
    return out


BONE_MAP_FORMAT = "eigenmotion-bone-map"


def save_bone_map(path, mapping):
    """Write a bone map (avatar bone → target bone) as JSON."""
    import json
    import pathlib

    mapping = _checked_map(mapping, str(path))
    path = pathlib.Path(path)
    if not path.parent.is_dir():
        raise InputError(f"cannot write {str(path)!r}: folder {str(path.parent)!r} does not exist")
    path.write_text(json.dumps({"format": BONE_MAP_FORMAT, "version": 1, "map": mapping},
                               indent=1, sort_keys=True))
    return path


def load_bone_map(path):
    """Read a bone map written by :func:`save_bone_map`; clear errors for bad files."""
    import json
    import pathlib

    path = pathlib.Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such bone map file") from None
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: not a JSON bone map ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != BONE_MAP_FORMAT:
        raise InputError(f"{path}: not an Eigenmotion bone map (format {doc.get('format')!r})"
                         if isinstance(doc, dict) else f"{path}: not an Eigenmotion bone map")
    return _checked_map(doc.get("map"), str(path))


def _checked_map(mapping, where):
    if not isinstance(mapping, dict) or not mapping:
        raise InputError(f"{where}: a bone map must map avatar bones to target bone names")
    unknown = sorted(k for k in mapping if k not in rig.BONE_NAMES)
    if unknown:
        raise InputError(f"{where}: unknown avatar bones {', '.join(unknown)}; the avatar has "
                         f"{', '.join(rig.BONE_NAMES)}")
    bad = sorted(k for k, v in mapping.items() if not isinstance(v, str) or not v)
    if bad:
        raise InputError(f"{where}: empty target bone for {', '.join(bad)}")
    return {k: mapping[k] for k in rig.BONE_NAMES if k in mapping}
