"""The bundled avatar's skeleton: bone layout, forward kinematics, contact probes.

Naming follows the common humanoid convention (Unity/Quaternius style:
``Hips``, ``Spine``, ``UpperArm.L`` …), so mapping to Mixamo, Rigify or BVH
rigs is a table lookup. Units are metres; z is up, the avatar faces −y
(Blender's front view looks at its face) and its left side is +x. The rest
pose is a T-pose, 1.75 m tall, feet on z = 0.

Poses are described by *world deltas*: for every bone, the rotation (in
armature axes) that takes its rest orientation to its posed one. They compose
naturally from joint angles (see :mod:`.motion_library`), and the Blender
layer converts them to pose-bone rotations with each bone's real rest matrix.
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["Bone", "BONES", "BONE_NAMES", "HEIGHT", "HINGES", "PROBES", "forward_kinematics",
           "probe_points", "bone_index", "bone_length", "rest_arrays"]

HEIGHT = 1.75


@dataclass(frozen=True)
class Bone:
    """One bone of the rest pose (armature space, metres)."""

    name: str
    parent: str | None
    head: tuple
    tail: tuple


def _sym(name, parent, head, tail):
    """The .L bone as given and its .R mirror (x negated)."""
    def mirror(p):
        return (-p[0], p[1], p[2])

    par_l = parent.replace("*", "L") if parent else None
    par_r = parent.replace("*", "R") if parent else None
    return [Bone(f"{name}.L", par_l, head, tail), Bone(f"{name}.R", par_r, mirror(head), mirror(tail))]


BONES = tuple([
    Bone("Hips", None, (0.0, 0.0, 0.95), (0.0, 0.0, 1.05)),
    Bone("Spine", "Hips", (0.0, 0.0, 1.05), (0.0, 0.0, 1.17)),
    Bone("Chest", "Spine", (0.0, 0.0, 1.17), (0.0, 0.0, 1.30)),
    Bone("UpperChest", "Chest", (0.0, 0.0, 1.30), (0.0, 0.0, 1.44)),
    Bone("Neck", "UpperChest", (0.0, 0.0, 1.44), (0.0, 0.0, 1.55)),
    Bone("Head", "Neck", (0.0, 0.0, 1.55), (0.0, 0.0, 1.75)),
    *_sym("Shoulder", "UpperChest", (0.03, 0.0, 1.40), (0.17, 0.0, 1.41)),
    *_sym("UpperArm", "Shoulder.*", (0.17, 0.0, 1.41), (0.45, 0.0, 1.41)),
    *_sym("LowerArm", "UpperArm.*", (0.45, 0.0, 1.41), (0.70, 0.0, 1.41)),
    *_sym("Hand", "LowerArm.*", (0.70, 0.0, 1.41), (0.87, 0.0, 1.41)),
    *_sym("UpperLeg", "Hips", (0.10, 0.0, 0.93), (0.10, -0.01, 0.50)),
    *_sym("LowerLeg", "UpperLeg.*", (0.10, -0.01, 0.50), (0.10, 0.0, 0.085)),
    *_sym("Foot", "LowerLeg.*", (0.10, 0.0, 0.085), (0.10, -0.13, 0.025)),
    *_sym("Toes", "Foot.*", (0.10, -0.13, 0.025), (0.10, -0.20, 0.02)),
])
BONE_NAMES = tuple(b.name for b in BONES)
_INDEX = {name: i for i, name in enumerate(BONE_NAMES)}

# Hinge joints: child bone → axis (armature rest axes) about which it may only
# bend one way; a positive bend about this axis is the anatomical direction.
HINGES = {
    "LowerLeg.L": (1.0, 0.0, 0.0), "LowerLeg.R": (1.0, 0.0, 0.0),
    "LowerArm.L": (0.0, 0.0, -1.0), "LowerArm.R": (0.0, 0.0, 1.0),
}

# Contact probes approximating the body surface: (bone, fraction along it,
# offset in rest axes, radius). Grounding keeps the lowest probe on the floor.
PROBES = (
    [(f"{b}.{s}", frac, (dx * (1 if s == "L" else -1), dy, dz), 0.0) for s in "LR"
     for b, frac, dx, dy, dz in (
         ("Foot", 0.0, 0.0, 0.03, -0.085), ("Foot", 0.0, 0.04, 0.03, -0.07),
         ("Foot", 0.0, -0.04, 0.03, -0.07), ("Foot", 0.0, 0.0, 0.075, -0.06),
         ("Toes", 0.0, 0.0, 0.0, -0.025), ("Toes", 0.0, 0.045, 0.0, -0.012),
         ("Toes", 0.0, -0.045, 0.0, -0.012), ("Toes", 1.0, 0.0, -0.01, -0.015))]
    + [(b, f, (0.0, 0.0, 0.0), r) for b, r in (("Hips", 0.12), ("Spine", 0.12), ("Chest", 0.13),
                                                 ("UpperChest", 0.13), ("Head", 0.10))
       for f in (0.0, 0.5, 1.0)]
    + [(f"{b}.{s}", f, (0.0, 0.0, 0.0), r) for s in "LR"
       for b, r in (("Shoulder", 0.07), ("UpperLeg", 0.075), ("LowerLeg", 0.055), ("UpperArm", 0.058),
                    ("LowerArm", 0.045), ("Hand", 0.035)) for f in (0.0, 0.5, 1.0)]
)
FOOT_PROBES = 16  # the first sixteen probes are the soles


def bone_index(name):
    """Row of a bone in :data:`BONES`."""
    return _INDEX[name]


def bone_length(name):
    """Rest length of a bone in metres."""
    bone = BONES[_INDEX[name]]
    return float(np.linalg.norm(np.subtract(bone.tail, bone.head)))


def rest_arrays():
    """Rest heads and tails, float64 arrays of shape (n_bones, 3)."""
    heads = np.array([b.head for b in BONES], dtype=np.float64)
    tails = np.array([b.tail for b in BONES], dtype=np.float64)
    return heads, tails


def forward_kinematics(deltas, root_offset):
    """Posed bone heads and tails from world-delta rotations.

    Parameters
    ----------
    deltas : ndarray, shape (T, n_bones, 3, 3)
        Rotation of every bone relative to its rest orientation, armature axes.
    root_offset : ndarray, shape (T, 3)
        Translation of the Hips' head from its rest position.

    Returns
    -------
    heads, tails : ndarray of float64, shape (T, n_bones, 3)
    """
    rest_h, rest_t = rest_arrays()
    T = deltas.shape[0]
    heads = np.empty((T, len(BONES), 3))
    tails = np.empty((T, len(BONES), 3))
    for i, bone in enumerate(BONES):
        if bone.parent is None:
            heads[:, i] = rest_h[i] + root_offset
        else:
            p = _INDEX[bone.parent]
            heads[:, i] = heads[:, p] + np.einsum("tij,j->ti", deltas[:, p], rest_h[i] - rest_h[p])
        tails[:, i] = heads[:, i] + np.einsum("tij,j->ti", deltas[:, i], rest_t[i] - rest_h[i])
    return heads, tails


def probe_points(deltas, heads, tails):
    """World positions and radii of the contact probes.

    Returns
    -------
    points : ndarray, shape (T, n_probes, 3)
    radii : ndarray, shape (n_probes,)
    """
    pts = []
    for bone, frac, offset, _ in PROBES:
        i = _INDEX[bone]
        base = heads[:, i] + frac * (tails[:, i] - heads[:, i])
        pts.append(base + np.einsum("tij,j->ti", deltas[:, i], np.asarray(offset)))
    return np.stack(pts, axis=1), np.array([p[3] for p in PROBES])
