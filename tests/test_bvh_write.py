"""BVH text from a skeleton's motion: axes, units, channels (core, no Blender)."""

import numpy as np
import pytest

from eigenmotion.core.errors import InputError
from eigenmotion.core.rotations import axis_rotation
from eigenmotion.core.transfer.bvh_write import bvh_text


def _parse(text):
    head, motion = text.split("MOTION\n")
    offsets = [tuple(float(v) for v in line.split()[1:]) for line in head.splitlines()
               if line.strip().startswith("OFFSET")]
    rows = [[float(v) for v in line.split()] for line in motion.splitlines()[2:]]
    return offsets, np.array(rows)


def _two_joints(turn):
    heads = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.5]])      # hips, spine above (Blender z up)
    turns = np.stack([np.stack([turn, turn])])                 # one frame, both joints turned
    return (["Hips", "Spine"], [-1, 0], heads, turns, np.array([[0.2, -0.3, 1.0]]), 30.0)


def test_y_up_writes_blender_z_as_y_and_a_turn_about_z_as_one_about_y():
    offsets, rows = _parse(bvh_text(*_two_joints(axis_rotation("z", 90.0))))
    assert offsets[0] == pytest.approx((0.0, 1.0, 0.0)) and offsets[1] == pytest.approx((0.0, 0.5, 0.0))
    # Root position (x, z, -y); then Z, X, Y rotation channels: the root turned 90° about Y,
    # the child not at all relative to it.
    np.testing.assert_allclose(rows[0], [0.2, 1.0, 0.3, 0.0, 0.0, 90.0, 0.0, 0.0, 0.0], atol=1e-6)


def test_z_up_keeps_blender_axes():
    offsets, rows = _parse(bvh_text(*_two_joints(axis_rotation("z", 90.0)), y_up=False))
    assert offsets[0] == pytest.approx((0.0, 0.0, 1.0))
    np.testing.assert_allclose(rows[0, :6], [0.2, -0.3, 1.0, 90.0, 0.0, 0.0], atol=1e-6)


def test_a_skeleton_without_one_root_is_refused():
    names, _, heads, turns, root, fps = _two_joints(np.eye(3))
    with pytest.raises(InputError, match="a BVH skeleton needs one root and every parent before"):
        bvh_text(names, [-1, -1], heads, turns, root, fps)
    with pytest.raises(InputError, match="the frame rate must be positive, got 0"):
        bvh_text(names, [-1, 0], heads, turns, root, 0)
