"""Database build in Blender: projection and silhouettes against Blender, operator = CLI, bad input."""

import os
import pathlib
import shutil
import time

import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import CancelledError, InputError, MotionDatabase, view_threshold, view_thresholds
from eigenmotion.core.render.camera import PinholeCamera, ring_poses
from eigenmotion.core.render.raster import ClosedMeshRasteriser, rasterise_views

SHARED = pathlib.Path(__file__).resolve().parents[2] / "shared" / "data"

ASSET = pathlib.Path(__file__).resolve().parents[1] / "assets" / "eigenmotion_avatar.blend"


def _matrix(rows):
    import mathutils  # only importable once bpy is (the blend fixture)

    return mathutils.Matrix(rows)


def scene_state(bpy):
    ring = bpy.data.collections.get("Eigenmotion Ring")
    ring_objects = {o.name for o in ring.objects} if ring else set()
    return (sorted(o.name for o in bpy.data.objects if o.name not in ring_objects),
            sorted(a.name for a in bpy.data.actions), sorted(m.name for m in bpy.data.meshes),
            sorted(c.name for c in bpy.data.collections if c.name != "Eigenmotion Ring"),
            bpy.context.scene.frame_current)


@pytest.mark.parametrize("fit, res, shift", [
    ("AUTO", (128, 96), (0.05, 0.1)), ("AUTO", (96, 128), (0.1, -0.05)),
    ("VERTICAL", (200, 100), (0.03, 0.1)), ("HORIZONTAL", (100, 200), (0.2, 0.1)),
])
def test_projection_matches_blender(blend, fit, res, shift):
    from bpy_extras.object_utils import world_to_camera_view

    bpy = blend
    scene = bpy.context.scene
    data = bpy.data.cameras.new("cam")
    cam = bpy.data.objects.new("cam", data)
    scene.collection.objects.link(cam)
    rng = np.random.default_rng(7)
    for view in ring_poses((0, 0, 1), 4.0, 8, (0, 30, -20))[::5]:
        cam.matrix_world = _matrix(view.matrix_world.tolist())
        data.lens, data.sensor_fit, data.sensor_width, data.sensor_height = 35, fit, 36, 24
        data.shift_x, data.shift_y = shift
        scene.render.resolution_x, scene.render.resolution_y = res
        scene.render.resolution_percentage = 100
        bpy.context.view_layer.update()
        model = PinholeCamera(np.array(cam.matrix_world), 35, 36, 24, fit, res, shift)
        pts = rng.normal(size=(30, 3)) * 0.5 + [0, 0, 1]
        xy, depth = model.project(pts)
        ref = np.array([world_to_camera_view(scene, cam, __import__('mathutils').Vector(p))[:] for p in pts])
        np.testing.assert_allclose(xy, np.column_stack([ref[:, 0] * res[0], (1 - ref[:, 1]) * res[1]]),
                                   atol=1e-3)
        np.testing.assert_allclose(depth, ref[:, 2], atol=1e-5)


def test_silhouettes_match_blender_render(blend, tmp_path):
    """Workbench render (alpha, no anti-aliasing) is the oracle of our rasterisers."""
    import cv2

    from eigenmotion.addon.services import avatar as ab
    from eigenmotion.addon.services.action_api import assign_action

    bpy = blend
    bpy.ops.wm.open_mainfile(filepath=str(ASSET))
    scene = bpy.context.scene
    arm, body = bpy.data.objects[ab.ARMATURE_NAME], bpy.data.objects[ab.BODY_NAME]
    data = bpy.data.cameras.new("oracle")
    cam = bpy.data.objects.new("oracle", data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.engine = "BLENDER_WORKBENCH"
    scene.render.film_transparent = True
    scene.display.render_aa = "OFF"
    scene.render.resolution_x = scene.render.resolution_y = 128
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    _, tris = ab.mesh_arrays(body.data)
    fast = ClosedMeshRasteriser(tris)
    ious = []
    for motion, frame in (("fall", 30), ("pick_up", 30), ("wave_both_hands", 40), ("walk", 10)):
        assign_action(arm, bpy.data.actions[ab.ACTION_PREFIX + motion])
        scene.frame_set(frame)
        verts = ab.evaluated_vertices(body)
        for view in ring_poses((0, 0, 0.8), 4.5, 4, (0, 35))[::3]:
            cam.matrix_world = _matrix(view.matrix_world.tolist())
            bpy.context.view_layer.update()
            scene.render.filepath = str(tmp_path / "oracle.png")
            bpy.ops.render.render(write_still=True)
            alpha = cv2.imread(scene.render.filepath, cv2.IMREAD_UNCHANGED)[..., 3] > 127
            model = PinholeCamera(np.array(cam.matrix_world), data.lens, data.sensor_width,
                                  data.sensor_height, data.sensor_fit, (128, 128))
            ours = fast.render_cameras(verts, [model], (128, 128))[0] > 0
            per_triangle = rasterise_views(model.project(verts)[0][None], tris, (128, 128))[0] > 0
            # The two rasterisers may disagree only on pixel centres lying on an outline
            # edge (the per-triangle one counts edges within 1e-3 px as inside).
            assert np.count_nonzero(ours != per_triangle) <= 2
            ious.append((ours & alpha).sum() / (ours | alpha).sum())
    assert min(ious) >= 0.98, ious


def small_build_args(out):
    return ["build", "--out", str(out), "--actions", "walk,fall,cover_head", "--azimuths", "4",
            "--elevations", "0,30", "--resolution", "96", "--quiet"]


def test_operator_and_cli_build_identical_databases(blend, tmp_path):
    bpy = blend
    before = scene_state(bpy)
    assert cli.main(small_build_args(tmp_path / "cli.sqlite")) == 0
    assert scene_state(bpy) == before  # only the ring collection is added
    ring = bpy.data.collections["Eigenmotion Ring"]
    assert len([o for o in ring.objects if o.type == "CAMERA"]) == 8
    s = bpy.context.scene.eigenmotion
    s.database_path = str(tmp_path / "op.sqlite")
    s.build.actions, s.build.azimuths, s.build.elevations, s.build.resolution = \
        "walk,fall,cover_head", 4, "0, 30", 96
    assert bpy.ops.eigenmotion.build_database() == {"FINISHED"}
    assert s.build.status.startswith("24 entries, 3 motions, 8 views")
    with MotionDatabase.load(tmp_path / "cli.sqlite") as a, MotionDatabase.load(tmp_path / "op.sqlite") as b:
        assert a.entries == b.entries and len(a) == 24
        assert a.template.get_params() == b.template.get_params() and a.template.phases == 2
        # Both calibrate the acceptance distance on the ring by default.
        assert a.threshold == b.threshold == view_threshold(a.coordinates(), a.entries)
        assert a.motion_thresholds == b.motion_thresholds \
            == view_thresholds(a.coordinates(), a.entries)
        assert sorted(a.motion_thresholds) == ["cover_head", "fall", "walk"]
        np.testing.assert_array_equal(a.coordinates(), b.coordinates())
        np.testing.assert_array_equal(a.eigenspace.components_, b.eigenspace.components_)
        assert {e.motion for e in a.entries} == {"walk", "fall", "cover_head"}
        assert {(e.azimuth_deg, e.elevation_deg) for e in a.entries} == \
            {(az, el) for az in (0.0, 90.0, 180.0, 270.0) for el in (0.0, 30.0)}


def test_cancel_writes_nothing_and_restores_the_scene(blend, tmp_path):
    from eigenmotion.addon.services.database_build import BuildOptions, build

    before = scene_state(blend)
    out = tmp_path / "cancelled.sqlite"
    steps = []
    with pytest.raises(CancelledError, match="nothing was written"):
        build(BuildOptions(output=str(out), actions=("walk", "fall"), n_azimuths=2),
              progress=steps.append, should_cancel=lambda: len(steps) >= 2)
    assert not out.exists() and list(tmp_path.iterdir()) == []
    assert scene_state(blend) == before


def test_a_library_variant_is_filmed_as_itself_and_answers_its_motion(blend, tmp_path):
    # A fall forward's entries answer "fall" and key its own action, EM_fall_forward.
    from eigenmotion.addon.services.database_build import BuildOptions, build

    report = build(BuildOptions(output=str(tmp_path / "v.sqlite"),
                                actions=("fall_forward", "walk"), n_azimuths=2))
    with MotionDatabase.load(report.path) as db:
        assert sorted(db.motions) == ["fall", "walk"]
        assert {e.action for e in db.entries if e.motion == "fall"} == {"EM_fall_forward"}
        assert {e.action for e in db.entries if e.motion == "walk"} == {"EM_walk"}


def _custom_rig(bpy, with_mesh=True, moving=True):
    """A two-bone 'tail' armature with a box mesh: a non-human rig."""
    arm_data = bpy.data.armatures.new("TailRig")
    arm = bpy.data.objects.new("Tail", arm_data)
    bpy.context.scene.collection.objects.link(arm)
    bpy.context.view_layer.objects.active = arm
    bpy.ops.object.mode_set(mode="EDIT")
    root = arm_data.edit_bones.new("root")
    root.head, root.tail = (0, 0, 0.2), (0, 0, 0.8)
    tip = arm_data.edit_bones.new("tip")
    tip.head, tip.tail, tip.parent = (0, 0, 0.8), (0, 0, 1.4), root
    bpy.ops.object.mode_set(mode="OBJECT")
    if with_mesh:
        import bmesh

        mesh = bpy.data.meshes.new("TailMesh")
        bm = bmesh.new()
        bmesh.ops.create_cube(bm, size=1.0)
        for v in bm.verts:
            v.co = (v.co.x * 0.2, v.co.y * 0.2, (v.co.z + 0.5) * 1.2 + 0.2)
        bm.to_mesh(mesh)
        bm.free()
        obj = bpy.data.objects.new("TailBody", mesh)
        bpy.context.scene.collection.objects.link(obj)
        group = obj.vertex_groups.new(name="tip")
        group.add([v.index for v in mesh.vertices if v.co.z > 0.8], 1.0, "REPLACE")
        group = obj.vertex_groups.new(name="root")
        group.add([v.index for v in mesh.vertices if v.co.z <= 0.8], 1.0, "REPLACE")
        obj.parent = arm
        obj.modifiers.new("Armature", "ARMATURE").object = arm
    action = bpy.data.actions.new("TailWag")
    arm.animation_data_create()
    arm.animation_data.action = action
    pb = arm.pose.bones["root"]
    pb.rotation_mode = "XYZ"
    for frame, angle in ((1, 0.0), (12, 0.6 if moving else 0.0), (24, 0.0)):
        pb.rotation_euler = (0.0, angle, 0.0)
        pb.keyframe_insert("rotation_euler", frame=frame)
    return arm, action


def test_builds_a_non_human_rig(blend, tmp_path):
    arm, action = _custom_rig(blend)
    out = tmp_path / "tail.sqlite"
    assert cli.main(["build", "--out", str(out), "--avatar", "Tail", "--actions", "TailWag",
                     "--azimuths", "6", "--elevations", "0", "--quiet"]) == 0
    with MotionDatabase.load(out) as db:
        assert db.motions == ["TailWag"] and 1 <= len(db) <= 6
    assert arm.animation_data.action == action


@pytest.mark.parametrize("case, message", [
    ("not_armature", "'Cube' is not an armature object in this file; it has no armature"),
    ("no_mesh", "armature 'Tail' deforms no mesh"),
    ("still", "action 'TailWag' does not move: no camera sees any motion"),
    ("unwritable", "folder '/nonexistent/folder' does not exist"),
    ("no_cameras", "the camera ring needs at least one azimuth"),
    ("no_action", "no action named 'Moonwalk' in this file or the bundled library"),
])
def test_bad_input_is_reported_and_nothing_is_left(blend, tmp_path, capsys, case, message):
    from eigenmotion.addon.services.database_build import BuildOptions, build

    bpy = blend
    out = tmp_path / "bad.sqlite"
    opts = {"output": str(out), "avatar": "Tail", "actions": ("TailWag",), "n_azimuths": 4,
            "elevations": (0.0,)}
    if case == "not_armature":
        mesh = bpy.data.meshes.new("Cube")
        bpy.context.scene.collection.objects.link(bpy.data.objects.new("Cube", mesh))
        opts["avatar"] = "Cube"
    else:
        _custom_rig(bpy, with_mesh=case != "no_mesh", moving=case != "still")
    if case == "unwritable":
        opts["output"] = "/nonexistent/folder/db.sqlite"
    if case == "no_cameras":
        opts["n_azimuths"] = 0
    if case == "no_action":
        opts["actions"] = ("Moonwalk",)
    before = scene_state(bpy)
    with pytest.raises(InputError, match=message):
        build(BuildOptions(**opts))
    assert not out.exists()
    assert scene_state(bpy) == before
    capsys.readouterr()
    cli_args = ["build", "--out", opts["output"], "--avatar", opts["avatar"], "--actions",
                ",".join(opts["actions"]), "--azimuths", str(opts["n_azimuths"]),
                "--elevations", "0", "--quiet"]
    assert cli.main(cli_args) == 2
    assert message.replace("\\", "") in capsys.readouterr().err
    assert not out.exists()


def test_empty_database_field_uses_the_default_database(blend, tmp_path):
    """No path chosen: Build writes the preferences' default database and Inspect reads it."""
    bpy = blend
    from eigenmotion.addon.ui import preferences

    s = bpy.context.scene.eigenmotion
    s.database_path = ""
    s.build.actions, s.build.azimuths, s.build.elevations, s.build.resolution = "walk,fall", 4, "0", 64
    default = preferences.default_database()
    # Not enabled through the add-on manager: no preferences, Blender's user data folder.
    assert preferences.get() is None and preferences.tab_name() == "Eigenmotion"
    assert default.parent == pathlib.Path(os.environ["BLENDER_USER_RESOURCES"], "datafiles",
                                          "eigenmotion", "databases")
    default.unlink(missing_ok=True)
    try:
        assert bpy.ops.eigenmotion.build_database() == {"FINISHED"}
        assert default.is_file() and s.database_path == ""
        assert bpy.ops.eigenmotion.inspect_database() == {"FINISHED"}
        assert s.database_status.startswith("8 entries, 2 motions")
    finally:
        default.unlink(missing_ok=True)


@pytest.mark.parametrize("arg, stored", [("none", None), ("0.5", 0.5)])
def test_build_threshold_choices(blend, tmp_path, arg, stored):
    out = tmp_path / "t.sqlite"
    assert cli.main(small_build_args(out) + ["--threshold", arg]) == 0
    with MotionDatabase.load(out) as db:
        assert db.threshold == stored
        assert db.motion_thresholds == {}  # a set distance (or none) applies to every motion


@pytest.mark.parametrize("arg, message", [
    ("abc", "expected 'views', 'none' or a distance, got 'abc'"),
    ("-1", "the threshold must be positive, got -1"),
])
def test_build_threshold_bad_values(blend, tmp_path, capsys, arg, message):
    from eigenmotion.addon.services.database_build import BuildOptions, build

    with pytest.raises(SystemExit):
        cli.main(small_build_args(tmp_path / "t.sqlite") + ["--threshold", arg])
    assert message in capsys.readouterr().err
    with pytest.raises(InputError, match="threshold must be 'views', None or a positive distance, "
                                         "got 'abc'"):
        build(BuildOptions(output=str(tmp_path / "t.sqlite"), actions=("walk",), threshold="abc"))
    assert not (tmp_path / "t.sqlite").exists()


def test_build_out_never_replaces_what_it_should_not(blend, saved_synthetic_db, tmp_path, capsys):
    """Issue 17: ``build --out`` is refused, before any filming, onto a database that holds
    footage takes (unless --force), a read-only one, a file of another kind and the opened
    .blend; a plain database is replaced."""
    _custom_rig(blend)
    quick = ["--avatar", "Tail", "--actions", "TailWag", "--azimuths", "6", "--elevations", "0",
             "--quiet"]

    def refused(out, *extra):
        before = out.read_bytes()
        t0 = time.perf_counter()
        assert cli.main(["build", "--out", str(out), *quick, *extra]) == 2
        assert time.perf_counter() - t0 < 1.0    # refused before filming
        assert out.read_bytes() == before
        return capsys.readouterr().err.strip().removeprefix("eigenmotion: error: ")

    taught = tmp_path / "taught.sqlite"
    with MotionDatabase.load(saved_synthetic_db) as db:   # six entries of two footage takes
        db.entries = tuple(e._replace(origin="footage", take=i % 2) if i < 6 else e
                           for i, e in enumerate(db.entries))
        db.save(taught)
    assert refused(taught) == (
        f"{taught} holds 2 footage takes: a build replaces the whole database and would lose "
        f"them; give --force (the panel: Replace Footage Takes) to replace it, or build to "
        f"another file")
    taught.chmod(0o444)
    try:
        assert refused(taught, "--force") == \
            f"the database {str(taught)!r} is read-only; not replaced"
    finally:
        taught.chmod(0o644)
    notes = tmp_path / "notes.sqlite"
    notes.write_text("not a database\n")
    assert refused(notes) == (f"the database {str(notes)!r} exists and is not an Eigenmotion "
                              f"motion database; not replaced (remove it or choose another name)")
    scene = tmp_path / "scene.blend"
    blend.ops.wm.save_as_mainfile(filepath=str(scene))
    assert refused(scene) == (f"the database {str(scene)!r} is the opened .blend file this "
                              f"command reads; write it to another file")
    assert cli.main(["build", "--out", str(taught), *quick, "--force"]) == 0
    with MotionDatabase.load(taught) as db:
        assert db.motions == ["TailWag"]
    plain = tmp_path / "plain.sqlite"
    shutil.copy(saved_synthetic_db, plain)
    assert cli.main(["build", "--out", str(plain), *quick]) == 0


def test_a_truncated_bvh_is_named_without_blenders_traceback(blend, tmp_path, capsys):
    take = SHARED / "mocap" / "lafan1" / "fallAndGetUp1_subject1.bvh"
    if not take.is_file():
        pytest.skip(f"mocap take not found at {take}")
    cut = tmp_path / "cut.bvh"
    data = take.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    assert cli.main(["build", "--out", str(tmp_path / "x.sqlite"), "--no-library", "--bvh",
                     str(cut), "--azimuths", "2", "--quiet"]) == 2
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    message = out.err.strip()
    assert message.startswith(f"eigenmotion: error: {cut}: line ") and message.endswith(
        "values, the hierarchy has 69 channels (truncated or damaged)"), message
