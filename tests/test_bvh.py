"""Real motion capture (../shared/data/mocap) retargeted onto the avatar and filmed."""

import pathlib

import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import InputError, MotionDatabase
from eigenmotion.core.avatar import rig
from eigenmotion.core.transfer.bvh_to_avatar import BONE_MAPS, detect_bone_map

MOCAP = pathlib.Path(__file__).resolve().parents[2] / "shared" / "data" / "mocap"
needs_mocap = pytest.mark.skipif(not MOCAP.is_dir(), reason=f"mocap data not found at {MOCAP}")

TAKES = {
    "bandai_namco": ("walk", "bandai_namco/Bandai-Namco-Research-Motiondataset-2/"
                             "dataset-2_walk_normal_001.bvh", "1-120"),
    "mixamo_lafan": ("fall", "lafan1/fallAndGetUp1_subject1.bvh", "140-240"),
    "seed_soma": ("pick_up", "seed/item_pick_up_standing_R_001__A410.bvh", "1-424"),
    "cc_base": ("jump", "cmu_iclone/002_04.bvh", "1-241"),
}

TINY_BVH = """HIERARCHY
ROOT A
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT B
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 10 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.033333
0 0 0 0 0 0 0 0 0
0 0 0 10 0 0 5 0 0
0 0 0 20 0 0 10 0 0
"""


def test_detect_bone_map_names_what_is_missing():
    assert detect_bone_map(BONE_MAPS["cc_base"].values()) == "cc_base"
    partial = [n for n in BONE_MAPS["mixamo_lafan"].values() if n != "LeftToe"]
    with pytest.raises(InputError, match="closest to the 'mixamo_lafan' bone map but lacks joints: LeftToe"):
        detect_bone_map(partial)
    with pytest.raises(InputError, match="maps to no avatar bone"):
        detect_bone_map(["A", "B"])


@needs_mocap
@pytest.mark.parametrize("convention", sorted(TAKES))
def test_real_takes_retarget_onto_the_avatar(blend, convention):
    from eigenmotion.addon.services.bvh_import import read_joint_positions
    from eigenmotion.core.transfer.bvh_to_avatar import retarget_positions

    _, rel, span = TAKES[convention]
    a, b = (int(x) for x in span.split("-"))
    objects_before = len(blend.data.objects)
    key, joints, fps = read_joint_positions(MOCAP / rel, (a, b))
    assert key == convention and len(blend.data.objects) == objects_before  # import removed
    deltas, root = retarget_positions(joints, BONE_MAPS[key], fps)
    assert deltas.shape[0] == pytest.approx((b - a) / fps * 30 + 1, abs=1)
    heads, tails = rig.forward_kinematics(deltas, root)
    rh, rt = rig.rest_arrays()
    np.testing.assert_allclose(np.linalg.norm(tails - heads, axis=-1),
                               np.broadcast_to(np.linalg.norm(rt - rh, axis=-1), heads.shape[:2]),
                               atol=1e-6)
    pts, radii = rig.probe_points(deltas, heads, tails)
    assert (pts[..., 2] - radii).min() == pytest.approx(0.0, abs=1e-6)  # standing on the floor
    assert np.linalg.norm(np.diff(tails, axis=0), axis=-1).mean() > 0.002  # it moves
    # Upright at some point, head at a human height.
    assert tails[:, rig.bone_index("Head"), 2].max() > 1.4


@needs_mocap
def test_build_films_real_mocap(blend, tmp_path):
    out = tmp_path / "mocap.sqlite"
    args = ["build", "--out", str(out), "--no-library", "--azimuths", "4", "--elevations", "0",
            "--resolution", "96", "--bvh-window", "45", "--bvh-stride", "45", "--quiet"]
    for motion, rel, span in TAKES.values():
        args += ["--bvh", f"{motion}={MOCAP / rel}:{span}"]
    before = (len(blend.data.objects), len(blend.data.actions))
    assert cli.main(args) == 0
    with MotionDatabase.load(out) as db:
        assert set(db.motions) == {"walk", "fall", "pick_up", "jump"}
        assert all(e.action.startswith("EM_bvh_") for e in db.entries)
    ring_cams = len(blend.data.collections["Eigenmotion Ring"].objects)
    # Only the ring is left behind: imports, retargeted actions and the avatar are removed.
    assert (len(blend.data.objects), len(blend.data.actions)) == (before[0] + ring_cams, before[1])


@pytest.mark.parametrize("content, message", [
    ("this is not a bvh\n", "not a BVH file"),
    (TINY_BVH, "maps to no avatar bone"),
])
def test_bad_bvh_files(blend, tmp_path, content, message):
    from eigenmotion.addon.services.database_build import BuildOptions, build

    bad = tmp_path / "bad.bvh"
    bad.write_text(content)
    out = tmp_path / "db.sqlite"
    with pytest.raises(InputError, match=message) as info:
        build(BuildOptions(output=str(out), library=False, bvh=(str(bad),), n_azimuths=2))
    assert str(bad) in str(info.value)
    assert not out.exists() and not [a for a in blend.data.actions if a.name.startswith("EM_")]


def test_bvh_spec_errors(blend, tmp_path):
    from eigenmotion.addon.services.bvh_import import parse_spec

    with pytest.raises(InputError, match="does not exist"):
        parse_spec(str(tmp_path / "missing.bvh"))
    with pytest.raises(InputError, match="holds no .bvh files"):
        parse_spec(str(tmp_path))
    (tmp_path / "a.bvh").write_text(TINY_BVH)
    with pytest.raises(InputError, match="frame range 9-3 is empty"):
        parse_spec(f"walk={tmp_path / 'a.bvh'}:9-3")
    assert parse_spec(f"walk={tmp_path / 'a.bvh'}:1-3")[0::2] == ("walk", (1, 3))
