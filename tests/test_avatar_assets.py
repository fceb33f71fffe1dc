"""The bundled avatar .blend: rig, body, variants and motion quality, in Blender."""

import pathlib

import numpy as np
import pytest

from eigenmotion.core import MotionTemplate, StillMotionError
from eigenmotion.core.avatar import rig
from eigenmotion.core.avatar.motion_library import MOTION_IDS, motion_spec

ASSET = pathlib.Path(__file__).resolve().parents[1] / "assets" / "eigenmotion_avatar.blend"


def open_asset(bpy):
    assert ASSET.is_file(), f"{ASSET} is missing: run `make assets`"
    bpy.ops.wm.open_mainfile(filepath=str(ASSET))
    from eigenmotion.addon.services import avatar as ab

    return ab, bpy.data.objects[ab.ARMATURE_NAME], bpy.data.objects[ab.BODY_NAME]


def reset(bpy):
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


@pytest.fixture(scope="module")
def played(registered):
    """Every library action played once: bone, vertex and template data per motion."""
    bpy = registered
    ab, arm, body = open_asset(bpy)
    from eigenmotion.addon.services import action_api
    groups = {g.index: g.name for g in body.vertex_groups}
    n = len(body.data.vertices)
    owner = np.full(n, "", dtype=object)
    best = np.zeros(n)
    for v in body.data.vertices:
        for g in v.groups:
            if g.weight > best[v.index]:
                best[v.index], owner[v.index] = g.weight, groups[g.group]
    feet = {s: np.flatnonzero([o in (f"Foot.{s}", f"Toes.{s}") for o in owner]) for s in "LR"}
    rest = {b.name: np.array(b.matrix_local)[:3, :3] for b in arm.data.bones}
    lengths = np.array([arm.data.bones[name].length for name in rig.BONE_NAMES])
    out = {"feet": feet, "rest": rest, "lengths": lengths, "motions": {}}
    scene = bpy.context.scene
    for motion_id in MOTION_IDS:
        action = bpy.data.actions[ab.ACTION_PREFIX + motion_id]
        action_api.assign_action(arm, action)
        rec = {"heads": [], "tails": [], "rots": [], "minz": [], "feet": {"L": [], "R": []},
               "disp": [], "quats": [], "meta": dict(action["eigenmotion"])}
        first = None
        for f in range(int(action.frame_start), int(action.frame_end) + 1):
            scene.frame_set(f)
            pbs = [arm.pose.bones[name] for name in rig.BONE_NAMES]
            rec["heads"].append([tuple(pb.head) for pb in pbs])
            rec["tails"].append([tuple(pb.tail) for pb in pbs])
            rec["rots"].append([np.array(pb.matrix)[:3, :3] for pb in pbs])
            rec["quats"].append([tuple(pb.rotation_quaternion) for pb in pbs])
            verts = ab.evaluated_vertices(body)
            first = verts if first is None else first
            rec["minz"].append(verts[:, 2].min())
            rec["disp"].append(np.linalg.norm(verts - first, axis=1).mean())
            for s in "LR":
                rec["feet"][s].append(verts[feet[s]])
        for key in ("heads", "tails", "rots", "minz", "disp", "quats"):
            rec[key] = np.array(rec[key])
        rec["feet"] = {s: np.array(v) for s, v in rec["feet"].items()}
        rec["sil"] = ab.motion_silhouettes(arm, body, action, (0.0, 90.0), (120, 120))
        out["motions"][motion_id] = rec
    reset(bpy)
    return out


def test_rig_and_body(blend):
    ab, arm, body = open_asset(blend)
    assert sorted(b.name for b in arm.data.bones) == sorted(rig.BONE_NAMES)
    for bone in rig.BONES:
        parent = arm.data.bones[bone.name].parent
        assert (parent.name if parent else None) == bone.parent
    assert all(b.use_deform for b in arm.data.bones)
    verts, tris = ab.mesh_arrays(body.data)
    assert 5000 <= len(tris) <= 20000
    assert verts[:, 2].min() == pytest.approx(0.0, abs=0.01)
    assert verts[:, 2].max() == pytest.approx(1.75, abs=0.03)
    # A closed surface: every edge is shared by exactly two faces.
    edges = np.sort(np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()
    assert body.parent == arm and body.modifiers["Armature"].object == arm
    assert arm.get("eigenmotion_avatar") == 1


def test_skin_weights(blend):
    ab, arm, body = open_asset(blend)
    names = {g.index: g.name for g in body.vertex_groups}
    for v in body.data.vertices:
        ws = {names[g.group]: g.weight for g in v.groups if g.weight > 0}
        assert 1 <= len(ws) <= 3 and sum(ws.values()) == pytest.approx(1.0, abs=1e-4)
        legs = {n[-1] for n in ws if n.split(".")[0] in ("UpperLeg", "LowerLeg", "Foot", "Toes")}
        assert len(legs) <= 1, f"vertex {v.index} is weighted to both legs: {ws}"


def test_body_variants(blend):
    ab, arm, body = open_asset(blend)
    keys = body.data.shape_keys.key_blocks
    assert [k.name for k in keys] == ["Basis", "slim", "heavy"]
    basis = np.array([v.co[:] for v in keys["Basis"].data])
    waist = np.abs(basis[:, 2] - 1.08) < 0.03
    width = {}
    for name in ("Basis", "slim", "heavy"):
        co = np.array([v.co[:] for v in keys[name].data])
        width[name] = np.ptp(co[waist, 0])
        assert np.ptp(co[:, 2]) == pytest.approx(np.ptp(basis[:, 2]), abs=0.02)  # same height
    assert width["slim"] < 0.92 * width["Basis"] < 0.92 * 0.92 * width["heavy"]


@pytest.mark.parametrize("variant", ["Basis", "slim", "heavy"])
def test_silhouette_is_one_solid_figure_from_every_side(blend, variant):
    import cv2

    from eigenmotion.core.render.raster import orthographic_view, rasterise_silhouette

    ab, arm, body = open_asset(blend)
    if variant != "Basis":
        body.data.shape_keys.key_blocks[variant].value = 1.0
    verts = ab.evaluated_vertices(body)
    _, tris = ab.mesh_arrays(body.data)
    for az in range(0, 360, 45):
        s = orthographic_view(verts, az)
        px = np.column_stack([100 + s[:, 0] * 100, 190 - s[:, 1] * 100])
        mask = rasterise_silhouette(px, tris, (200, 200))
        n_parts, _ = cv2.connectedComponents(mask)
        assert n_parts == 2, f"azimuth {az}: {n_parts - 1} pieces"
        # Culling back faces must not open cracks in a closed body (edge pixels may differ).
        unculled = rasterise_silhouette(px, tris, (200, 200), cull_backfaces=False)
        assert np.count_nonzero(mask != unculled) <= 0.002 * np.count_nonzero(unculled)
        rows = np.flatnonzero(mask.any(axis=1))
        assert (rows[-1] - rows[0]) / 100 == pytest.approx(1.75, abs=0.04)


def test_actions_carry_metadata(blend):
    ab, arm, body = open_asset(blend)
    for motion_id in MOTION_IDS:
        action = blend.data.actions[ab.ACTION_PREFIX + motion_id]
        meta = action["eigenmotion"]
        assert meta["id"] == motion_id and meta["label"] and meta["description"]
        assert meta["motion"] == motion_spec(motion_id).motion   # what its entries answer
        assert meta["fps"] == 30.0 and isinstance(bool(meta["loops"]), bool)
        assert (meta["frame_start"], meta["frame_end"]) == tuple(action.frame_range)
        assert 1.0 <= (meta["frame_end"] - 1) / meta["fps"] <= 4.0
        assert action.use_fake_user


@pytest.mark.parametrize("motion_id", MOTION_IDS)
def test_motion_quality(played, motion_id):
    rec = played["motions"][motion_id]
    heads, tails = rec["heads"], rec["tails"]
    assert np.isfinite(heads).all() and np.isfinite(tails).all()
    np.testing.assert_allclose(np.linalg.norm(tails - heads, axis=-1),
                               np.broadcast_to(played["lengths"], heads.shape[:2]), atol=1e-4)
    # Knees and elbows bend only the anatomical way.
    for child, axis in rig.HINGES.items():
        c = rig.bone_index(child)
        p = rig.bone_index(rig.BONES[c].parent)
        rest_p = played["rest"][rig.BONE_NAMES[p]]
        hinge = np.einsum("tij,jk,k->ti", rec["rots"][:, p], rest_p.T, np.asarray(axis))
        up = tails[:, p] - heads[:, p]
        down = tails[:, c] - heads[:, c]
        bend = np.einsum("ti,ti->t", np.cross(up, down), hinge)
        assert bend.min() >= -1e-5, f"{child} bends backwards"
    for s in "LR":
        assert rec["feet"][s][..., 2].min() >= -0.02, f"foot {s} below the floor"
    assert rec["minz"].min() >= -0.03
    assert rec["disp"].mean() > 0.03, "the motion hardly moves"


def test_walk_feet_do_not_slide_in_stance(played):
    for motion_id in ("walk", "run"):
        for s in "LR":
            foot = played["motions"][motion_id]["feet"][s]
            low = foot[..., 2].min(axis=1)
            centre = foot[..., :2].mean(axis=1)
            stance = (low[:-1] < 0.005) & (low[1:] < 0.005)
            assert stance.sum() >= 5, f"{motion_id}: foot {s} is never planted"
            slide = np.linalg.norm(np.diff(centre, axis=0), axis=1)[stance]
            assert slide.max() < 0.004, f"{motion_id}: foot {s} slides {slide.max():.4f} m/frame"


def test_motions_end_where_they_should(played):
    m = played["motions"]
    hips = rig.bone_index("Hips")
    for motion_id in ("fall", "sit_hold_stomach"):
        assert m[motion_id]["heads"][-1, hips, 2] < 0.45, motion_id
    cover = m["cover_head"]
    head_base = cover["heads"][-1, rig.bone_index("Head"), 2]
    for side in "LR":
        i = rig.bone_index(f"Hand.{side}")
        assert (cover["heads"][-1, i, 2] + cover["tails"][-1, i, 2]) / 2 > head_base
    assert m["jump"]["minz"].max() > 0.05, "the jump never leaves the ground"
    for motion_id in ("walk", "run"):
        q = m[motion_id]["quats"]
        assert np.abs(np.einsum("bi,bi->b", q[0], q[-1])).min() > 0.9999, motion_id
        assert np.linalg.norm(m[motion_id]["heads"][-1, hips] - m[motion_id]["heads"][0, hips]) > 0.5


def test_motions_are_distinguishable(played):
    """Templates from the front and from the side differ for every pair of motions.

    Measured by weighted IoU (sum of minima over sum of maxima of the
    max-normalised templates): a binary IoU would call sit_down and stand_up
    equal, since one is the other backwards and only the recency weighting of
    the template tells them apart. Variants of one motion (a fall forward, a fall) may
    look alike: they give the same answer. A slow walk seen head-on by this orthographic
    camera hardly changes (only the build's perspective ring sees it come closer), so a
    clip may be still in one of the two views, never in both.
    """
    mt = MotionTemplate()
    moving = {}
    for az in (0.0, 90.0):
        images = {}
        for k, v in played["motions"].items():
            try:
                images[k] = mt.image(v["sil"][az])
            except StillMotionError:
                continue
            moving[k] = moving.get(k, 0) + 1
        images = {k: v / v.max() for k, v in images.items()}
        names = sorted(images)
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                if motion_spec(a).motion == motion_spec(b).motion:
                    continue
                iou = np.minimum(images[a], images[b]).sum() / np.maximum(images[a], images[b]).sum()
                assert iou < 0.75, f"{a} and {b} look alike from azimuth {az}: IoU {iou:.2f}"
    assert set(moving) == set(played["motions"])


def test_rebuild_is_identical(blend):
    """`make assets` is deterministic: a fresh build equals the committed file."""
    from eigenmotion.addon.services import action_api

    def fingerprint(ab, arm, body):
        verts, tris = ab.mesh_arrays(body.data)
        weights = sorted((v.index, g.group, round(g.weight, 6)) for v in body.data.vertices
                         for g in v.groups)
        keys = {k.name: np.array([d.co[:] for d in k.data]) for k in body.data.shape_keys.key_blocks}
        curves = {}
        for motion_id in MOTION_IDS:
            action = blend.data.actions[ab.ACTION_PREFIX + motion_id]
            action_api.assign_action(arm, action)
            samples = []
            for f in (1, int(action.frame_end) // 2, int(action.frame_end)):
                blend.context.scene.frame_set(f)
                samples.append([tuple(pb.matrix.col[3]) + tuple(pb.rotation_quaternion)
                                for pb in arm.pose.bones])
            curves[motion_id] = np.array(samples)
        return verts, tris, weights, keys, curves

    ab, arm, body = open_asset(blend)
    committed = fingerprint(ab, arm, body)
    reset(blend)
    arm, body, _ = ab.build_avatar()
    rebuilt = fingerprint(ab, arm, body)
    np.testing.assert_allclose(rebuilt[0], committed[0], atol=1e-6)
    np.testing.assert_array_equal(rebuilt[1], committed[1])
    assert rebuilt[2] == committed[2]
    for name in committed[3]:
        np.testing.assert_allclose(rebuilt[3][name], committed[3][name], atol=1e-6)
    for motion_id in MOTION_IDS:
        np.testing.assert_allclose(rebuilt[4][motion_id], committed[4][motion_id], atol=1e-5)
