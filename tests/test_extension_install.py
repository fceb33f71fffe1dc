"""The built extension installs into Blender, works from its installed package, and uninstalls."""

import os
import pathlib
import subprocess
import sys
import textwrap

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]

SCRIPT = textwrap.dedent("""
    import importlib, pathlib, sys
    import bpy
    zip_path, work = sys.argv[1], pathlib.Path(sys.argv[2])
    assert bpy.ops.extensions.package_install_files(
        filepath=zip_path, repo="user_default", enable_on_install=True) == {"FINISHED"}
    pkg = importlib.import_module("bl_ext.user_default.eigenmotion")
    assert pathlib.Path(pkg.__file__).is_relative_to(work), pkg.__file__
    assert hasattr(bpy.ops.eigenmotion, "capture_footage")
    # Preferences: the default database folder is the extension's user folder, and the
    # sidebar tab can be renamed (the panels move).
    prefs = bpy.context.preferences.addons["bl_ext.user_default.eigenmotion"].preferences
    addon_prefs = importlib.import_module("bl_ext.user_default.eigenmotion.addon.ui.preferences")
    folder = addon_prefs.database_folder(create=True)
    assert folder.is_dir() and folder.is_relative_to(work / "user"), folder
    assert folder == pathlib.Path(bpy.utils.extension_path_user(
        "bl_ext.user_default.eigenmotion", path="databases")), folder
    prefs.tab_name = "Mocap"
    assert bpy.types.EIGENMOTION_PT_capture.bl_category == "Mocap"
    assert bpy.types.EIGENMOTION_PT_main.is_registered
    prefs.database_folder = str(work / "dbs")
    assert addon_prefs.default_database() == work / "dbs" / "library.sqlite"
    build = importlib.import_module("bl_ext.user_default.eigenmotion.addon.services.database_build")
    report = build.build(build.BuildOptions(output=str(work / "db.sqlite"),
                                            actions=("walk", "pick_up", "fall"), n_azimuths=6,
                                            elevations=(0.0, 30.0), resolution=96))
    assert report.entries >= 12, report
    video = work / "clip.avi"  # rendered by the test from the source checkout (tools/)
    import cv2
    service = importlib.import_module("bl_ext.user_default.eigenmotion.core.footage.service")
    doc, segments, _ = service.capture_video(str(video), str(report.path),
                                             plate=cv2.imread(str(video.with_suffix(".plate.png"))))
    print("SEGMENTS", [(s.motion, s.start_frame, s.end_frame) for s in segments])
    assert doc["segments"], doc
    assert bpy.ops.extensions.package_uninstall(repo_index=1, pkg_id="eigenmotion") == {"FINISHED"}
    assert not (work / "user" / "extensions" / "user_default" / "eigenmotion").exists()
    print("INSTALL-TEST-OK", flush=True)
    import os
    os._exit(0)  # bpy 4.2 can crash while tearing down at exit; the test is over by then
""")

# The footage helper is a developer tool (not shipped): it runs from the checkout.
RENDER = textwrap.dedent("""
    import pathlib, sys
    from tools.package_alias import load_package
    load_package()
    from tools.avatar_footage import render_avatar_footage
    render_avatar_footage("pick_up", pathlib.Path(sys.argv[1]), 30.0, 15.0)
""")


def test_install_build_capture_uninstall(tmp_path):
    bpy = pytest.importorskip("bpy", reason="the bpy module is not installed (make setup)")
    tool = pathlib.Path(bpy.utils.resource_path("LOCAL"), "scripts", "addons_core", "bl_pkg",
                        "cli", "blender_ext.py")
    if not tool.is_file():
        pytest.skip(f"this bpy build has no {tool}")
    out = tmp_path / "dist"
    out.mkdir()
    build = subprocess.run([sys.executable, str(tool), "build", "--source-dir", str(REPO),
                            "--output-dir", str(out)], capture_output=True, text=True)
    assert build.returncode == 0, build.stdout + build.stderr
    (zip_path,) = out.glob("eigenmotion-*.zip")
    render = subprocess.run([sys.executable, "-c", RENDER, str(tmp_path / "clip.avi")], cwd=REPO,
                            capture_output=True, text=True, timeout=600)
    assert render.returncode == 0, render.stdout[-3000:] + render.stderr[-3000:]
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(zip_path), str(tmp_path)], env=env,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0 and "INSTALL-TEST-OK" in run.stdout, run.stdout[-3000:] + run.stderr[-3000:]
