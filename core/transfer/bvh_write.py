"""A keyed skeleton → BVH text, Y-up and in metres, as other tools expect.

BVH has no units and no up axis of its own; the convention (CMU, Motion
Builder, Blender's importer with its defaults) is Y up, −Z forward. Blender
works Z up, so a world point (x, y, z) is written (x, z, −y), a rotation R is
written C·R·Cᵀ with that change of axes C, and positions in world metres
(armature units times the object's scale). Every joint's rest frame is the
world's, so a joint's channel rotation is its turn from rest relative to its
parent's: Lⱼ = Dₚᵀ·Dⱼ with D the world turn from rest. Rotations are written
as Z, X, Y Euler angles (degrees), unwrapped over time so no channel jumps by
a full turn between frames.
"""

import numpy as np

from ..errors import InputError

__all__ = ["BLENDER_TO_BVH", "bvh_text"]

# Blender (x, y, z), Z up and −Y forward → BVH (x, y, z), Y up and −Z forward.
BLENDER_TO_BVH = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _zxy_degrees(r):
    """Euler angles (..., 3) in degrees, (z, x, y), of rotations R = Rz·Rx·Ry (..., 3, 3)."""
    x = np.arcsin(np.clip(r[..., 2, 1], -1.0, 1.0))
    y = np.arctan2(-r[..., 2, 0], r[..., 2, 2])
    z = np.arctan2(-r[..., 0, 1], r[..., 1, 1])
    return np.degrees(np.stack([z, x, y], axis=-1))


def bvh_text(names, parents, heads, turns, root_positions, fps, ends=None, y_up=True):
    """The BVH document of a skeleton's motion.

    Parameters
    ----------
    names : sequence of str
        Joint names, parents before children.
    parents : sequence of int
        Parent index of each joint, -1 for the root (exactly one).
    heads : ndarray, shape (n, 3)
        Rest joint positions, world metres, Blender axes.
    turns : ndarray, shape (T, n, 3, 3)
        World turn of each joint from its rest orientation, per frame, Blender axes.
    root_positions : ndarray, shape (T, 3)
        The root joint's position per frame, world metres, Blender axes.
    fps : float
    ends : ndarray, shape (n, 3), optional
        Rest tail of each joint's bone (world metres, Blender axes): the end sites of
        the leaves (default: 5 cm up from the joint).
    y_up : bool, default True
        Write Y up (the convention); False keeps Blender's Z-up axes.

    Returns
    -------
    str
    """
    parents = list(parents)
    if parents.count(-1) != 1 or any(p >= i for i, p in enumerate(parents)):
        raise InputError("a BVH skeleton needs one root and every parent before its children")
    if not fps > 0:
        raise InputError(f"the frame rate must be positive, got {fps}")
    c = BLENDER_TO_BVH if y_up else np.eye(3)
    heads = np.asarray(heads, dtype=np.float64) @ c.T
    turns = np.einsum("ij,tnjk,lk->tnil", c, np.asarray(turns, dtype=np.float64), c)
    root = np.asarray(root_positions, dtype=np.float64) @ c.T
    tips = None if ends is None else np.asarray(ends, dtype=np.float64) @ c.T - heads
    parent_turns = np.stack([turns[:, p] if p >= 0 else np.broadcast_to(np.eye(3), turns[:, 0].shape)
                             for p in parents], axis=1)
    local = np.swapaxes(parent_turns, -1, -2) @ turns
    angles = np.unwrap(np.radians(_zxy_degrees(local)), axis=0)
    lines = ["HIERARCHY"]
    children = {i: [j for j, p in enumerate(parents) if p == i] for i in range(len(names))}

    def joint(i, depth):
        pad = "\t" * depth
        offset = heads[i] - (heads[parents[i]] if parents[i] >= 0 else 0.0)
        lines.append(f"{pad}{'ROOT' if parents[i] < 0 else 'JOINT'} {names[i]}")
        lines.append(f"{pad}{{")
        lines.append(f"{pad}\tOFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}")
        lines.append(f"{pad}\tCHANNELS " + ("6 Xposition Yposition Zposition " if parents[i] < 0
                                            else "3 ") + "Zrotation Xrotation Yrotation")
        for j in children[i]:
            joint(j, depth + 1)
        if not children[i]:
            lines.append(f"{pad}\tEnd Site")
            lines.append(f"{pad}\t{{")
            tip = (0.0, 0.05, 0.0) if tips is None else tips[i]
            lines.append(f"{pad}\t\tOFFSET {tip[0]:.6f} {tip[1]:.6f} {tip[2]:.6f}")
            lines.append(f"{pad}\t}}")
        lines.append(f"{pad}}}")

    joint(parents.index(-1), 0)
    lines += ["MOTION", f"Frames: {turns.shape[0]}", f"Frame Time: {1.0 / fps:.6f}"]
    order = [i for i in _depth_first(parents.index(-1), children)]
    for t in range(turns.shape[0]):
        values = list(root[t]) + [v for i in order for v in np.degrees(angles[t, i])]
        lines.append(" ".join(f"{v:.6f}" for v in values))
    return "\n".join(lines) + "\n"


def _depth_first(i, children):
    yield i
    for j in children[i]:
        yield from _depth_first(j, children)
