"""The avatar's skeleton and motion library, checked in pure numpy."""

import numpy as np
import pytest

from eigenmotion.core import InputError
from eigenmotion.core.avatar import rig
from eigenmotion.core.avatar.motion_library import (
    FPS,
    MOTION_IDS,
    MOTIONS,
    build_clip,
    clip_id_of,
    motion_spec,
)
from eigenmotion.core.avatar.posing import DOFS, NEUTRAL, compose, interpolate_keys
from eigenmotion.core.rotations import axis_rotation, matrix_to_quaternion, quaternion_to_matrix

PATENT_SIX = ("lift_heavy", "pick_up", "sit_hold_stomach", "cover_head", "walk", "fall")
MORE = ("run", "jump", "wave_one_hand", "wave_both_hands", "sit_down", "stand_up", "bend")


def test_skeleton_layout():
    assert 20 <= len(rig.BONES) <= 25
    seen = set()
    for bone in rig.BONES:
        assert bone.parent is None or bone.parent in seen, f"{bone.name} before its parent"
        seen.add(bone.name)
    heads, tails = rig.rest_arrays()
    assert tails[:, 2].max() == pytest.approx(rig.HEIGHT)
    for b in rig.BONES:
        if b.name.endswith(".L"):
            r = rig.BONES[rig.bone_index(b.name[:-2] + ".R")]
            assert np.allclose(np.array(b.head) * [-1, 1, 1], r.head)
            assert b.head[0] > 0  # left is +x; the avatar faces -y
    assert tails[rig.bone_index("Toes.L"), 1] < 0  # toes point to -y


def test_rotation_helpers_round_trip(rng):
    m = axis_rotation("z", rng.uniform(-180, 180, 50)) @ axis_rotation("x", rng.uniform(-180, 180, 50))
    np.testing.assert_allclose(quaternion_to_matrix(matrix_to_quaternion(m)), m, atol=1e-12)
    np.testing.assert_allclose(axis_rotation("x", 90) @ [0, 0, -1], [0, 1, 0], atol=1e-12)


@pytest.mark.parametrize("dof", [d[:-2] for d in DOFS if d.endswith("_l")])
def test_sided_angles_mirror(dof):
    pose = {f"{dof}_l": 35.0, f"{dof}_r": 35.0, "elbow_l": 30.0, "elbow_r": 30.0}
    d = interpolate_keys(np.zeros(1), [(0.0, pose)])
    heads, tails = rig.forward_kinematics(compose(d), np.zeros((1, 3)))
    for i, b in enumerate(rig.BONES):
        if b.name.endswith(".L"):
            j = rig.bone_index(b.name[:-2] + ".R")
            np.testing.assert_allclose(tails[0, i] * [-1, 1, 1], tails[0, j], atol=1e-12)


def test_library_has_the_patent_motions_and_more():
    assert set(PATENT_SIX + MORE) <= set(MOTION_IDS)
    for motion_id in MOTION_IDS:
        spec = motion_spec(motion_id)
        assert 1.0 <= spec.duration <= 4.0, motion_id
        assert spec.label and spec.description
    assert motion_spec("walk").loops and motion_spec("walk").root_motion
    with pytest.raises(InputError, match="unknown library motion 'moonwalk'"):
        motion_spec("moonwalk")


@pytest.mark.parametrize("motion_id", MOTION_IDS)
def test_clip_is_finite_grounded_and_rigid(motion_id):
    clip = build_clip(motion_id)
    assert clip.fps == FPS and clip.n_frames == round(clip.spec.duration * FPS) + 1
    assert np.isfinite(clip.deltas).all() and np.isfinite(clip.root).all()
    heads, tails = rig.forward_kinematics(clip.deltas, clip.root)
    rh, rt = rig.rest_arrays()
    np.testing.assert_allclose(np.linalg.norm(tails - heads, axis=-1),
                               np.broadcast_to(np.linalg.norm(rt - rh, axis=-1), heads.shape[:2]),
                               atol=1e-9)
    pts, radii = rig.probe_points(clip.deltas, heads, tails)
    assert (pts[..., 2] - radii).min() > -1e-6  # nothing below the floor


def test_poses_start_at_rest_stance():
    d = interpolate_keys(np.zeros(1), [(0.0, {})])
    assert {k: float(v[0]) for k, v in d.items()} == NEUTRAL


@pytest.mark.parametrize("motion_id", MOTION_IDS)
def test_no_clip_pops(motion_id):
    # The hips never jump (7.5 m/s is faster than a sprint) and no leg bone turns 30° in one
    # frame: a gait whose swing knee straightens in one frame at contact snaps the root back.
    clip = build_clip(motion_id)
    step = np.linalg.norm(np.diff(clip.root, axis=0), axis=1)
    assert step.max() < 0.25, f"root moves {step.max():.2f} m in one frame"
    legs = [rig.bone_index(b) for b in ("UpperLeg.L", "UpperLeg.R", "LowerLeg.L",
                                         "LowerLeg.R", "Foot.L", "Foot.R")]
    R = clip.deltas[:, legs]
    rel = np.einsum("tbji,tbjk->tbik", R[:-1], R[1:])
    turn = np.degrees(np.arccos(np.clip((np.trace(rel, axis1=2, axis2=3) - 1) / 2, -1, 1)))
    assert turn.max() < 30.0, f"a leg bone turns {turn.max():.0f}° in one frame"


@pytest.mark.parametrize("motion_id, speeds", [("walk", (0.8, 1.6)), ("walk_slow", (0.35, 0.8)),
                                              ("run", (1.8, 4.0))])
def test_gaits_travel_evenly_on_planted_feet(motion_id, speeds):
    # A gait carries the body forward at a steady walking / running speed (the root never
    # stops and snaps back), and a foot on the floor stays where it landed.
    clip = build_clip(motion_id)
    v = -np.diff(clip.root[:, 1]) * FPS  # forward is -y
    assert speeds[0] < v.mean() < speeds[1] and v.min() > 0.3 * v.mean(), (v.min(), v.mean())
    heads, tails = rig.forward_kinematics(clip.deltas, clip.root)
    pts, radii = rig.probe_points(clip.deltas, heads, tails)
    for side in "LR":
        idx = [i for i, p in enumerate(rig.PROBES[:rig.FOOT_PROBES]) if p[0].endswith(side)]
        low = (pts[:, idx, 2] - radii[idx]).min(axis=1) < 0.005
        on_floor = low[:-1] & low[1:]
        assert on_floor.sum() >= clip.n_frames // 3, f"foot {side} is hardly ever planted"
        slide = np.linalg.norm(np.diff(pts[:, idx, :2].mean(axis=1), axis=0), axis=1)[on_floor]
        assert slide.max() < 0.004, f"foot {side} slides {slide.max():.4f} m/frame on the floor"


def test_variants_answer_the_motion_they_vary():
    # A fall forward is filmed and keyed as itself but answered as "fall"; the answers
    # are the motions, each once, and no variant of a variant.
    variants = {m: motion_spec(m).motion for m in MOTION_IDS if motion_spec(m).variant_of}
    assert variants == {"fall_forward": "fall", "fall_walking": "fall", "fall_backward": "fall",
                        "fall_from_chair": "fall", "walk_slow": "walk"}
    assert set(MOTIONS) == set(MOTION_IDS) - set(variants)
    assert all(not motion_spec(m).variant_of for m in variants.values())
    assert motion_spec("walk_slow").loops == motion_spec("walk").loops
    assert clip_id_of("EM_fall_forward") == "fall_forward" and clip_id_of("EM_fall") == "fall"
    assert clip_id_of("EM_moonwalk") is None and clip_id_of("fall_forward") is None


@pytest.mark.parametrize("motion_id, facing", [("fall_forward", "down"), ("fall_backward", "up"),
                                                ("fall_from_chair", "side"), ("fall", "side")])
def test_falls_end_lying_the_way_they_fall(motion_id, facing):
    # Every fall ends with the body along the floor (hips and head within 0.35 m of it),
    # face down, face up or on the side as its name says.
    clip = build_clip(motion_id)
    heads, tails = rig.forward_kinematics(clip.deltas, clip.root)
    hips, head = heads[-1, rig.bone_index("Hips")], tails[-1, rig.bone_index("Head")]
    assert hips[2] < 0.35 and head[2] < 0.35, (hips, head)
    front = clip.deltas[-1, rig.bone_index("Chest")] @ [0.0, -1.0, 0.0]   # the chest's front
    expected = {"down": front[2] < -0.8, "up": front[2] > 0.8, "side": abs(front[2]) < 0.5}
    assert expected[facing], front
