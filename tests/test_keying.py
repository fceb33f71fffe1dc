"""Keying avatar motions onto other rigs: the user's character (../shared/data/avatars)."""

import atexit
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import InputError
from eigenmotion.core.avatar.motion_library import build_clip

AVATARS = pathlib.Path(__file__).resolve().parents[2] / "shared" / "data" / "avatars"
RIGS = {"quaternius": ("quaternius/modular_men_Casual.glb", "unity_quaternius"),
        "cesium_man": ("CesiumMan.glb", "cesium_man"),
        # Its thighs hang from Root, not from the hips.
        "quaternius_woman": ("quaternius/modular_women_Adventurer.glb", "unity_quaternius")}


RIG_SCRIPT = """
import sys, bpy
bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
bpy.ops.import_scene.gltf(filepath=sys.argv[-2])
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[-1])
"""
_RIG_BLENDS = {}


def rig_blend(rel):
    """The test avatar ``rel`` as a .blend, imported from its glTF once per session in a process
    of its own: Blender 4.2's glTF importer segfaults now and then (in ``create_bones``) when it
    runs late in a long test process, and a user's character comes from a .blend anyway."""
    path = AVATARS / rel
    if not path.is_file():
        pytest.skip(f"test avatar not found at {path}")
    if rel not in _RIG_BLENDS:
        folder = tempfile.mkdtemp(prefix="em-rig-")
        atexit.register(shutil.rmtree, folder, True)
        out = pathlib.Path(folder) / (path.stem + ".blend")
        subprocess.run([sys.executable, "-c", RIG_SCRIPT, str(path), str(out)], check=True,
                       capture_output=True, timeout=300)
        _RIG_BLENDS[rel] = out
    return _RIG_BLENDS[rel]


def import_rig(bpy, rel):
    """Append the avatar's objects to the open scene; the armature is made active and selected."""
    with bpy.data.libraries.load(str(rig_blend(rel)), link=False) as (src, dst):
        dst.objects = list(src.objects)
    for obj in dst.objects:
        bpy.context.scene.collection.objects.link(obj)
    arm = next(o for o in dst.objects if o.type == "ARMATURE")
    if arm.animation_data:
        arm.animation_data.action = None
    bpy.context.view_layer.objects.active = arm
    arm.select_set(True)
    bpy.context.view_layer.update()
    meshes = [o for o in dst.objects if o.type == "MESH" and o.find_armature() == arm]
    return arm, meshes


def lowest(meshes):
    from eigenmotion.addon.services.avatar import evaluated_vertices

    return min(evaluated_vertices(o)[:, 2].min() for o in meshes)


def moving_bones(arm, frames):
    """Bones whose world orientation changes over ``frames``."""
    import bpy

    scene = bpy.context.scene
    before = {}
    moved = set()
    for f in frames:
        scene.frame_set(f)
        for pb in arm.pose.bones:
            m = np.array(pb.matrix)[:3, :3]
            if pb.name in before and np.abs(m - before[pb.name]).max() > 1e-3:
                moved.add(pb.name)
            before.setdefault(pb.name, m)
    return moved


@pytest.mark.parametrize("rig", sorted(RIGS))
@pytest.mark.parametrize("motion", ["walk", "pick_up"])
def test_library_motion_keys_onto_other_rigs(blend, rig, motion):
    from eigenmotion.addon.services.keying import key_motion_on

    bpy = blend
    arm, meshes = import_rig(bpy, RIGS[rig][0])
    bpy.context.scene.frame_set(1)
    rest_floor = lowest(meshes)
    clip = build_clip(motion)
    action, key = key_motion_on(arm, clip.deltas, clip.root)
    assert key == RIGS[rig][1] and arm.animation_data.action == action
    frames = range(1, clip.n_frames + 1, 4)
    moved = moving_bones(arm, frames)
    legs = {"cesium_man": "leg_joint_L_2"}.get(rig, "LowerLeg.L")
    arms = {"cesium_man": "Skeleton_arm_joint_R"}.get(rig, "UpperArm.R")
    assert legs in moved and arms in moved
    floors = []
    for f in frames:
        bpy.context.scene.frame_set(f)
        floors.append(lowest(meshes))
    # Soles (the rig's own skin) on the floor: never more than 1.5 cm under it, standing on it.
    assert min(floors) > rest_floor - 0.015, (rest_floor, floors)
    assert abs(np.median(floors) - rest_floor) < 0.015, (rest_floor, floors)


def test_rekeying_replaces_the_previous_result(blend):
    from eigenmotion.addon.services.keying import key_motion_on

    arm, _ = import_rig(blend, RIGS["quaternius"][0])
    first, _ = key_motion_on(arm, build_clip("walk").deltas, build_clip("walk").root)
    second, _ = key_motion_on(arm, build_clip("fall").deltas, build_clip("fall").root)
    assert [a.name for a in blend.data.actions if a.name.startswith("EM_capture")] == ["EM_capture"]
    assert arm.animation_data.action == second and second.frame_range[1] == build_clip("fall").n_frames


def test_unmappable_armature_is_refused(blend):
    from eigenmotion.addon.services.keying import key_motion_on

    bpy = blend
    data = bpy.data.armatures.new("Snake")
    arm = bpy.data.objects.new("Snake", data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    bone = data.edit_bones.new("segment_1")
    bone.head, bone.tail = (0, 0, 0), (0, 1, 0)
    bpy.ops.object.mode_set(mode="OBJECT")
    clip = build_clip("walk")
    with pytest.raises(InputError, match="has no mappable bones"):
        key_motion_on(arm, clip.deltas, clip.root)
    assert not [a for a in bpy.data.actions if a.name.startswith("EM_")]


def test_capture_keys_the_recognised_motion(blend, capture_db, render_footage, tmp_path):
    bpy = blend
    db = capture_db
    video = tmp_path / "pick_up.avi"
    n, _ = render_footage("pick_up", video)
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    name = arm.name
    rig_file = tmp_path / "rig.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(rig_file))
    out = tmp_path / "keyed.blend"
    bvh = tmp_path / "keyed.bvh"
    assert cli.main(["capture", str(video), "--db", str(db), "--open", str(rig_file),
                     "--armature", name, "--blend", str(out), "--bvh", str(bvh),
                     "--plate", str(video.with_suffix(".plate.png")), "--quiet"]) == 0
    text = bvh.read_text()
    assert text.startswith("HIERARCHY") and "ROOT" in text and "MOTION" in text
    frames = int(text.split("Frames:")[1].split()[0])
    bpy.ops.wm.open_mainfile(filepath=str(out))
    arm = bpy.data.objects[name]
    action = arm.animation_data.action
    assert action.name == "EM_capture"
    scene = bpy.context.scene
    # Scene frame = footage frame: the footage's 30 fps, footage frame N on scene frame 1 + N.
    assert scene.render.fps / scene.render.fps_base == pytest.approx(30.0)
    assert (scene.frame_start, scene.frame_end) == (1, n) and frames == n
    assert tuple(action.frame_range) == (1.0, float(n))
    # The footage is the background of a scene camera matched to it.
    camera = scene.camera
    assert camera is not None and camera.name == "EM_footage"
    background = camera.data.background_images[0]
    assert background.source == "MOVIE_CLIP" and background.clip.frame_start == 1
    assert pathlib.Path(bpy.path.abspath(background.clip.filepath)) == video.resolve()
    assert (scene.render.resolution_x, scene.render.resolution_y) == (320, 240)
    import cv2

    from eigenmotion.addon.services.capture_keying import capture_onto

    plate = cv2.imread(str(video.with_suffix(".plate.png")))
    _, _, report = capture_onto(str(video), str(db), name, plate=plate, start=10)
    # A range keeps the footage's numbering.
    assert report["frames"] == (11, n) and report["camera"] is not None
    keyed = {}
    for motion, a, b in report["keyed"]:
        keyed[motion] = keyed.get(motion, 0) + b - a + 1
    assert max(keyed, key=keyed.get) == "pick_up", keyed  # the clip is keyed as pick_up
    assert report["bone_map"] == "unity_quaternius"
    with pytest.raises(InputError) as info:
        capture_onto(str(video), str(db), "NoSuchRig")
    assert str(info.value) == (f"'NoSuchRig' is not an armature object in this file; its "
                               f"armatures are {arm.name!r}")


def test_capture_operator_stores_segments_and_rekeys_overrides(blend, capture_db, render_footage,
                                                               tmp_path):
    bpy = blend
    db = capture_db
    video = tmp_path / "walk.avi"
    render_footage("walk", video, azimuth=75.0)
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    settings = bpy.context.scene.eigenmotion
    s = settings.capture
    with pytest.raises(RuntimeError, match="Choose the footage"):
        bpy.ops.eigenmotion.capture_footage()
    s.footage_path, settings.database_path, s.target = str(video), str(db), arm
    s.plate_path = str(video.with_suffix(".plate.png"))
    assert bpy.ops.eigenmotion.capture_footage() == {"FINISHED"}
    assert len(s.segments) >= 1 and "keyed onto" in s.status
    # The list shows each segment's distance against its nearest motion's own threshold.
    from eigenmotion.core import MotionDatabase

    with MotionDatabase.load(db) as loaded:
        own = loaded.motion_thresholds
    judged = [i for i in s.segments if i.accepted and i.motion != "still"]
    assert judged
    for item in judged:
        assert item.threshold == pytest.approx(own[item.motion], rel=1e-6)
        assert item.distance < item.threshold
    # A preview per segment: footage template above the matched database template, each
    # motion (left: first half, second half of the window) beside posture (right).
    image = bpy.data.images["EM_preview_00"]
    assert tuple(image.size) == (384, 192)
    px = np.array(image.pixels[:]).reshape(192, 384, 4)[..., 0]
    for half in (px[:96], px[96:]):
        assert half[:, :192].max() > 0.5 and half[:, 192:].max() > 0.5
    assert len([i for i in bpy.data.images if i.name.startswith("EM_preview_")]) == len(s.segments)
    # The same footage as a Blender Movie Clip.
    from eigenmotion.addon.ui.capture_operators import footage_path

    s.footage_path = ""
    s.footage_clip = bpy.data.movieclips.load(str(video))
    assert footage_path(s) == str(video)
    first = arm.animation_data.action
    assert first.name == "EM_capture"
    # Override every segment as a fall and key again: the pose at the end is lying.
    for item in s.segments:
        item.use_override, item.override = True, "fall"
    assert bpy.ops.eigenmotion.rekey_segments() == {"FINISHED"}
    bpy.context.scene.frame_set(bpy.context.scene.frame_end)
    hips = arm.pose.bones["Hips"]
    assert (arm.matrix_world @ hips.head).z < 0.5
    assert len([a for a in bpy.data.actions if a.name.startswith("EM_capture")]) == 1


def test_the_footage_camera_is_fitted_and_the_character_walks_where_the_avatar_went(
        blend, capture_db, render_footage, tmp_path):
    """Oracle: avatar footage filmed from 6 m at 15° down (camera 2.35 m high, 62° wide)."""
    from eigenmotion.addon.services.capture_keying import capture_onto

    bpy = blend
    video = tmp_path / "walk.avi"
    n, first = render_footage("walk", video, azimuth=90.0, elevation=15.0)
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    start = np.array(arm.matrix_world @ arm.pose.bones["Hips"].head)
    _, segments, report = capture_onto(str(video), str(capture_db), arm.name,
                                       plate=cv2_plate(video))
    cam = report["camera"]
    # The avatar walks near the picture's middle at one distance, where tilt and height
    # trade along a ridge and a 60° lens is assumed for the true 62°: 17.3° and 2.65 m
    # on Blender 5.0, 18.4° and 2.76 m on 4.2's render of the same footage.
    assert cam["pitch_deg"] == pytest.approx(15.0, abs=4.0), report
    assert cam["height_m"] == pytest.approx(2.35, rel=0.2), report
    scene = bpy.context.scene
    assert any(s.motion == "walk" for s in segments), segments

    def hips(frame):
        scene.frame_set(1 + frame)
        return np.array(arm.matrix_world @ arm.pose.bones["Hips"].head)

    # The avatar walked one cycle (1.27 m) across the view, the camera at its left.
    a, b = hips(first), hips(first + 36)
    assert np.linalg.norm((b - a)[:2]) == pytest.approx(1.27, rel=0.25)
    # Across the footage camera's view (it looks along +y), to the picture's left.
    assert scene.camera.name == "EM_footage" and (b - a)[0] < -3 * abs((b - a)[1])
    assert np.linalg.norm((hips(n - 1) - hips(first + 40))[:2]) < 0.15    # then stood
    scene.frame_set(1)
    assert np.linalg.norm(np.array(arm.matrix_world @ arm.pose.bones["Hips"].head)[:2]
                          - start[:2]) < 0.05      # the character starts where it stands


def cv2_plate(video):
    import cv2

    return cv2.imread(str(video.with_suffix(".plate.png")))


@pytest.mark.parametrize("scale,message", [
    ((1.0, 1.0, 1.7), r"is scaled unevenly \(1, 1, 1.7\): apply its scale"),
    ((-1.0, 1.0, 1.0), r"is mirrored \(a negative scale\): keyed, its left and right would swap"),
])
def test_an_unevenly_scaled_or_mirrored_armature_is_refused(blend, capture_db, tmp_path, scale,
                                                            message):
    from eigenmotion.addon.services.capture_keying import capture_onto

    bpy = blend
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    arm.scale = scale
    bpy.context.view_layer.update()
    with pytest.raises(InputError, match=message):
        capture_onto(str(tmp_path / "none.avi"), str(capture_db), arm.name)


def test_segments_as_nla_strips(blend, tmp_path):
    from eigenmotion.addon.services.capture_keying import key_segments
    from eigenmotion.core.footage.capture import Segment

    bpy = blend
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    bpy.context.scene.render.fps = 25
    segs = [Segment("walk", 0, 49, 0.3, 1.0, True, (0.0, 0.0), ()),
            Segment("still", 50, 59, 0.0, 1.0, True, None, ()),
            Segment("fall", 60, 129, 0.4, 1.0, True, (90.0, 0.0), ())]
    for _ in range(2):  # re-running replaces the strips
        report = key_segments(arm, segs, {"fps": 25.0, "frame_count": 130}, nla=True)
    tracks = [t for t in arm.animation_data.nla_tracks]
    assert [t.name for t in tracks] == ["EM_capture_00_walk", "EM_capture_01_fall"]
    strips = [t.strips[0] for t in tracks]
    assert strips[0].frame_start == 1 and strips[1].frame_start == 61
    assert strips[1].blend_in == 4 and strips[1].extrapolation == "HOLD_FORWARD"
    assert arm.animation_data.action is None and "EM_capture" not in bpy.data.actions
    assert report["keyed"] == [("walk", 0, 49), ("fall", 60, 129)]
    bpy.context.scene.frame_set(130)
    assert (arm.matrix_world @ arm.pose.bones["Hips"].head).z < 0.5  # lying after the fall


def test_bone_map_presets_round_trip_and_drive_keying(blend, tmp_path):
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS, load_bone_map, save_bone_map

    bpy = blend
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    s = bpy.context.scene.eigenmotion
    s.capture.target = arm
    m = s.bone_map
    assert bpy.ops.eigenmotion.fill_bone_map() == {"FINISHED"}
    assert {p.avatar: p.target for p in m.pairs} == TARGET_MAPS["unity_quaternius"]
    m.path = str(tmp_path / "quaternius.json")
    assert bpy.ops.eigenmotion.save_bone_map() == {"FINISHED"}
    assert load_bone_map(m.path) == TARGET_MAPS["unity_quaternius"]
    m.pairs.clear()
    assert bpy.ops.eigenmotion.load_bone_map() == {"FINISHED"} and len(m.pairs) == 20
    # A custom map that leaves the shoulders and hands out: only mapped bones are keyed.
    from eigenmotion.addon.services.capture_keying import key_segments
    from eigenmotion.core.footage.capture import Segment

    partial = {k: v for k, v in TARGET_MAPS["unity_quaternius"].items()
               if not k.startswith(("Shoulder", "Hand"))}
    report = key_segments(arm, [Segment("walk", 0, 36, 0.3, 1.0, True, (0.0, 0.0), ())],
                          {"fps": 30.0, "frame_count": 37},
                          mapping=partial)
    assert report["bone_map"] == "custom"
    paths = {fc.data_path for fc in _fcurves(arm.animation_data)}
    assert 'pose.bones["UpperLeg.L"].rotation_quaternion' in paths
    assert 'pose.bones["Shoulder.L"].rotation_quaternion' not in paths
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "eigenmotion-bone-map", "map": {"Tail": "x"}}')
    with pytest.raises(InputError, match="unknown avatar bones Tail"):
        load_bone_map(bad)
    bad.write_text("not json")
    with pytest.raises(InputError, match="not a JSON bone map"):
        load_bone_map(bad)
    with pytest.raises(InputError, match="no such bone map file"):
        load_bone_map(tmp_path / "missing.json")
    with pytest.raises(InputError, match="empty target bone for Hips"):
        save_bone_map(tmp_path / "x.json", {"Hips": ""})


def _fcurves(animation_data):
    action = animation_data.action
    if hasattr(action, "layers") and action.layers:
        return action.layers[0].strips[0].channelbag(animation_data.action_slot).fcurves
    return action.fcurves


def test_bvh_export_bad_input(blend, tmp_path):
    from eigenmotion.addon.services.bvh_export import export_bvh
    from eigenmotion.addon.services.keying import key_motion_on

    arm, _ = import_rig(blend, RIGS["quaternius"][0])
    with pytest.raises(InputError, match="has no animation to export"):
        export_bvh(arm, tmp_path / "a.bvh")
    key_motion_on(arm, build_clip("walk").deltas, build_clip("walk").root)
    with pytest.raises(InputError, match="does not exist"):
        export_bvh(arm, tmp_path / "missing" / "a.bvh")
    with pytest.raises(InputError, match="is not an armature object"):
        export_bvh("Nope", tmp_path / "a.bvh")
    notes = tmp_path / "notes.txt"
    notes.write_text("keep me")
    with pytest.raises(InputError, match="exists and is not a BVH file; not replaced"):
        export_bvh(arm, notes)
    assert notes.read_text() == "keep me"
    out = export_bvh(arm, tmp_path / "walk.bvh", 1, 37)
    assert "Frames: 37" in out.read_text()


def test_a_rigify_rig_is_keyed_through_its_controls(blend):
    """Rigify's deform bones follow its controls: keyed there, they would not move at all."""
    from eigenmotion.addon.services.keying import key_motion_on, target_skeleton
    from eigenmotion.addon.services.rigify_controls import CONTROLS, LEVELS
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS, transfer
    from tools.rigify_character import rigify_character

    bpy = blend
    assert sorted(CONTROLS) == sorted(c for level in LEVELS for c in level)
    rig, _ = rigify_character()
    clip = build_clip("walk")
    action, preset = key_motion_on(rig, clip.deltas, clip.root)
    assert preset == "rigify (controls)"
    paths = {fc.data_path for fc in _fcurves(rig.animation_data)}
    assert 'pose.bones["thigh_fk.L"].rotation_quaternion' in paths
    assert not any("DEF-" in p for p in paths)
    assert all(rig.pose.bones[s]["IK_FK"] == 1.0 for s in ("thigh_parent.L", "upper_arm_parent.R"))
    # Oracle: every deform bone points where the same motion aims it on a plain rig.
    skeleton = target_skeleton(rig)[0]
    wanted, _ = transfer(clip.deltas, clip.root, skeleton, TARGET_MAPS["rigify"])
    scene = bpy.context.scene
    start = None
    for f in range(1, clip.n_frames + 1, 6):
        scene.frame_set(f)
        for name in ("DEF-thigh.L", "DEF-shin.R", "DEF-upper_arm.R", "DEF-forearm.L",
                     "DEF-spine.003", "DEF-spine.006"):
            rest_y = np.array(rig.data.bones[name].matrix_local)[:3, 1]
            want = wanted[f - 1, skeleton.names.index(name)] @ rest_y
            got = np.array(rig.pose.bones[name].matrix)[:3, 1]
            assert np.degrees(np.arccos(np.clip(want @ got / np.linalg.norm(got), -1, 1))) < 1.0
        hips = np.array(rig.pose.bones["DEF-spine"].head)
        start = hips if start is None else start
    assert np.linalg.norm(hips - start) > 1.0      # the rig walks (deform bones travel)


@pytest.mark.parametrize("cyclic", [False, True])
def test_a_user_action_loops_when_blender_calls_it_cyclic(blend, cyclic):
    from eigenmotion.addon.services import avatar
    from eigenmotion.addon.services.action_clips import sample_action
    from eigenmotion.addon.services.database_build import ASSET_BLEND

    bpy = blend
    avatar.open_bundled_avatar(ASSET_BLEND)
    mine = bpy.data.actions["EM_walk"].copy()
    mine.name = "my_walk"
    mine.use_cyclic = cyclic
    clip = sample_action(mine)
    assert clip.spec.loops is cyclic and clip.spec.id == "my_walk"
    assert clip.n_frames == build_clip("walk").n_frames


@pytest.mark.parametrize("rig,scale", [("quaternius", 1.0), ("quaternius", 0.5),
                                       ("cesium_man", 1.0), ("quaternius_woman", 1.0)])
def test_bvh_export_is_y_up_metres_and_blender_reads_it_back_in_place(blend, tmp_path, rig, scale):
    """Oracle: Blender's own BVH importer, with its defaults, puts every joint back where the
    keyed character had it. The Quaternius rig is an armature object scaled by 100
    (centimetre bones), which Blender's exporter wrote at 1/100; scaled again by ``scale``."""
    from eigenmotion.addon.services.bvh_export import export_bvh
    from eigenmotion.addon.services.keying import key_motion_on

    bpy = blend
    arm, _ = import_rig(bpy, RIGS[rig][0])
    arm.scale = tuple(v * scale for v in arm.scale)
    bpy.context.view_layer.update()
    clip = build_clip("walk")
    key_motion_on(arm, clip.deltas, clip.root)
    out = export_bvh(arm, tmp_path / "walk.bvh", 1, clip.n_frames)
    text = out.read_text()
    assert "Frames: 37" in text and text.count("ROOT") == 1
    scene = bpy.context.scene

    def joints(obj, frame):
        scene.frame_set(frame)
        return {b.name: np.array(obj.matrix_world @ b.head) for b in obj.pose.bones}
    before = {f: joints(arm, f) for f in (1, 19, 37)}
    bpy.ops.import_anim.bvh(filepath=str(out))       # Blender's defaults: Y up, -Z forward
    imported = bpy.context.object
    assert imported is not arm and imported.type == "ARMATURE"
    hips, foot = {"quaternius": ("Hips", "Foot.L"), "quaternius_woman": ("Hips", "Foot.L"),
                  "cesium_man": ("Skeleton_torso_joint_1", "leg_joint_L_5")}[rig]
    for f, want in before.items():
        got = joints(imported, f)
        shared = [n for n in want if n in got]
        assert len(shared) >= 15 and foot in shared      # the legs are in the file
        err = max(np.linalg.norm(got[n] - want[n]) for n in shared)
        assert err < 0.01 * scale, (f, err)     # within a centimetre at the fingertips
    travelled = np.linalg.norm(before[37][hips] - before[1][hips])
    assert travelled > 0.5 * scale      # the walk's travel is in the file, not lost
    walked = np.linalg.norm(before[37][foot] - before[1][foot])
    assert walked == pytest.approx(travelled, abs=0.15 * scale)   # the legs walk with the body


@pytest.mark.parametrize("settings,message", [
    ({"field_of_view": 0.0}, "the field of view must be within 1-170 degrees, got 0.0"),
    ({"person_height": -1.0}, "the person's height must be 0.3-3 m, got -1.0"),
    ({"camera_height": float("nan")}, "the camera's height must be 0 .from the person's height. or up "
                                      "to 1000 m, got nan"),
    ({"camera_pitch": 95.0}, "the camera's tilt must be within ±89 degrees, got 95.0"),
])
def test_bad_camera_settings_are_refused_before_any_work(blend, capture_db, tmp_path, settings,
                                                         message):
    from eigenmotion.addon.services.capture_keying import capture_onto
    from eigenmotion.core.params import FollowParams

    arm, _ = import_rig(blend, RIGS["quaternius"][0])
    with pytest.raises(InputError, match=message):   # before the (missing) video is opened
        capture_onto(str(tmp_path / "missing.avi"), str(capture_db), arm.name,
                     follow=FollowParams(**settings))


def test_a_mixamo_named_rig_built_here_is_keyed_and_walks(blend):
    """A rig with Mixamo's bone names (the avatar's skeleton renamed): the preset is found,
    the legs move, the hips travel and the feet stay at the floor."""
    from eigenmotion.addon.services.avatar import build_armature
    from eigenmotion.addon.services.keying import key_motion_on
    from eigenmotion.core.transfer.avatar_to_character import TARGET_MAPS

    bpy = blend
    arm = build_armature(bpy.context.scene.collection)
    names = TARGET_MAPS["mixamo"]
    for bone in arm.data.bones:
        bone.name = names.get(bone.name, bone.name)
    clip = build_clip("walk")
    _, preset = key_motion_on(arm, clip.deltas, clip.root)
    assert preset == "mixamo"
    assert {"mixamorig:LeftLeg", "mixamorig:RightArm"} <= moving_bones(arm, range(1, 38, 4))
    scene = bpy.context.scene
    feet, hips = [], []
    for f in range(1, 38, 3):
        scene.frame_set(f)
        world = arm.matrix_world
        feet.append(min((world @ arm.pose.bones[f"mixamorig:{s}Foot"].head).z for s in ("Left", "Right")))
        hips.append(np.array(world @ arm.pose.bones["mixamorig:Hips"].head))
    rest_foot = min((arm.matrix_world @ arm.data.bones[f"mixamorig:{s}Foot"].head_local).z
                    for s in ("Left", "Right"))
    assert abs(np.median(feet) - rest_foot) < 0.02 and min(feet) > rest_foot - 0.02
    assert np.linalg.norm(hips[-1] - hips[0]) > 1.0


def test_rekeying_after_the_footage_moved_matches_the_camera_without_its_background(blend, tmp_path):
    """The capture document names a video that is gone: the camera is still fitted and made
    the scene camera, with no Movie Clip behind it, and nothing fails."""
    from eigenmotion.addon.services.capture_keying import key_segments
    from eigenmotion.core.footage.capture import Segment
    from eigenmotion.core.footage.track import TrackRecorder

    bpy = blend
    arm, _ = import_rig(bpy, RIGS["quaternius"][0])
    rec = TrackRecorder()
    for i in range(40):            # a 1.75 m-ish figure walking across at one distance
        mask = np.zeros((120, 160), np.uint8)
        mask[30:100, 20 + 2 * i:34 + 2 * i] = 255
        rec.push(i, mask)
    doc = {"video": str(tmp_path / "gone.mp4"), "fps": 25.0, "frame_count": 40,
           "size": [320, 240], "track": rec.track().to_json()}
    report = key_segments(arm, [Segment("walk", 0, 39, 0.3, 1.0, True, (90.0, 0.0), ())], doc)
    camera = bpy.context.scene.camera
    assert report["camera"] is not None and camera.name == "EM_footage"
    assert len(camera.data.background_images) == 0 and "EM_footage" not in bpy.data.movieclips


def test_a_skeleton_whose_bone_comes_before_its_parent_is_refused():
    from eigenmotion.core.transfer.avatar_to_character import TargetSkeleton

    with pytest.raises(InputError, match="bones must come after their parents; 'child' does not"):
        TargetSkeleton(("child", "root"), (1, -1), np.zeros((2, 3)))
