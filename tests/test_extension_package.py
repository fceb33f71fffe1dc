"""The repo is a valid Blender extension, and its zip holds only what ships."""

import pathlib
import subprocess
import sys
import tomllib
import zipfile

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]


def blender_ext():
    bpy = pytest.importorskip("bpy", reason="the bpy module is not installed (make setup)")
    tool = pathlib.Path(bpy.utils.resource_path("LOCAL"), "scripts", "addons_core", "bl_pkg",
                        "cli", "blender_ext.py")
    if not tool.is_file():
        pytest.skip(f"this bpy build has no {tool}")
    return tool


def test_manifest_fields():
    manifest = tomllib.loads((REPO / "blender_manifest.toml").read_text())
    assert manifest["schema_version"] == "1.0.0"
    assert manifest["id"] == "eigenmotion" and manifest["type"] == "add-on"
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert "files" in manifest["permissions"]
    excluded = manifest["build"]["paths_exclude_pattern"]
    for folder in ("/tests/", "/bench/", "/tools/", "/.ci/"):
        assert folder in excluded


def test_build_and_validate_zip(tmp_path):
    tool = blender_ext()
    build = subprocess.run([sys.executable, str(tool), "build", "--source-dir", str(REPO),
                            "--output-dir", str(tmp_path)], capture_output=True, text=True)
    assert build.returncode == 0, build.stdout + build.stderr
    (zip_path,) = tmp_path.glob("eigenmotion-*.zip")
    valid = subprocess.run([sys.executable, str(tool), "validate", str(zip_path)],
                           capture_output=True, text=True)
    assert valid.returncode == 0, valid.stdout + valid.stderr
    names = set(zipfile.ZipFile(zip_path).namelist())
    for required in ("__init__.py", "blender_manifest.toml", "cli.py", "core/method/index.py",
                     "core/method/database.py", "addon/__init__.py",
                     "addon/ui/database_operators.py", "assets/eigenmotion_avatar.blend"):
        assert required in names
    for name in names:
        top = name.split("/")[0]
        assert top not in {"tests", "bench", "tools", "docs", ".ci", ".venv", "build", ".git"}, name
        assert not name.endswith(".pyc") and name not in {"Makefile", "eigenmotion"}, name


def test_manifest_lists_wheels_and_platforms():
    from tools.make_extension import PLATFORMS, manifest_with_wheels

    text = (REPO / "blender_manifest.toml").read_text()
    wheels = ["opencv_python_headless-4.11.0.86-cp37-abi3-win_amd64.whl",
              "opencv_python_headless-4.11.0.86-cp37-abi3-manylinux_2_17_x86_64.whl"]
    out = tomllib.loads(manifest_with_wheels(text, wheels, ["windows-x64", "linux-x64"]))
    assert out["wheels"] == [f"./wheels/{w}" for w in wheels]
    assert out["platforms"] == ["windows-x64", "linux-x64"]
    assert out["permissions"] == tomllib.loads(text)["permissions"]
    # Written twice, the lists are replaced, not repeated.
    again = manifest_with_wheels(manifest_with_wheels(text, wheels, ["linux-x64"]), wheels[1:],
                                 ["linux-x64"])
    assert tomllib.loads(again)["wheels"] == [f"./wheels/{wheels[1]}"]
    assert set(PLATFORMS) == {"windows-x64", "linux-x64", "macos-arm64", "macos-x64"}
