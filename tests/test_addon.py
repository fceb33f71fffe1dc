"""The Blender layer: registration, settings, the inspect operator, the CLI."""

import json
import subprocess
import sys

import pytest

import eigenmotion
from eigenmotion import cli

REPO = eigenmotion.__path__[0]


def test_importing_the_package_does_not_import_blender():
    code = ("import sys; sys.path.insert(0, '.'); from tools.package_alias import load_package; "
            "load_package(); import eigenmotion.core, eigenmotion.cli; "
            "bad = [m for m in ('bpy', 'eigenmotion.addon') if m in sys.modules]; "
            "print(bad); sys.exit(1 if bad else 0)")
    run = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_registration_adds_settings_operator_and_panels(blend):
    bpy = blend
    scene = bpy.context.scene
    assert scene.eigenmotion.database_path == ""
    assert type(scene.eigenmotion).__name__ == "EIGENMOTION_PG_settings"
    assert hasattr(bpy.ops.eigenmotion, "inspect_database")
    for name in ("EIGENMOTION_PT_main", "EIGENMOTION_PT_database"):
        panel = getattr(bpy.types, name)
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == \
            ("VIEW_3D", "UI", "Eigenmotion")


def test_every_addon_module_ends_with_classes():
    import ast
    import importlib
    import pathlib

    for path in sorted(pathlib.Path(REPO, "addon").glob("*.py")):
        if path.name == "__init__.py":
            continue
        module = importlib.import_module(f"eigenmotion.addon.{path.stem}")
        assert isinstance(module.CLASSES, tuple), path.name
        last = ast.parse(path.read_text()).body[-1]
        assert isinstance(last, ast.Assign) and last.targets[0].id == "CLASSES", path.name
        for cls in module.CLASSES:
            if cls.__name__.startswith("EIGENMOTION_OT_"):
                assert cls.bl_idname.startswith("eigenmotion.")


def test_settings_are_reset_with_the_file(blend):
    bpy = blend
    bpy.context.scene.eigenmotion.database_path = "/tmp/x.sqlite"
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    assert bpy.context.scene.eigenmotion.database_path == ""


def test_operator_and_cli_say_the_same(blend, saved_synthetic_db, capsys):
    bpy = blend
    settings = bpy.context.scene.eigenmotion
    settings.database_path = str(saved_synthetic_db)
    assert bpy.ops.eigenmotion.inspect_database() == {"FINISHED"}
    capsys.readouterr()
    assert cli.main(["info", str(saved_synthetic_db), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert settings.database_entries == summary["entries"] == 112
    assert summary["index"] == {"n_digits": 8, "n_sections": 8, "cells": 1}   # 112 entries: one
    assert settings.database_motions == ", ".join(summary["motions"])
    assert settings.database_status == "112 entries, 7 motions, 16 views"
    # Blender's own command-line entry point runs the same main().
    from eigenmotion.addon.ui import cli_command

    assert cli_command.execute(["info", str(saved_synthetic_db), "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == summary


def test_operator_reports_bad_database(blend, tmp_path, capsys):
    bpy = blend
    settings = bpy.context.scene.eigenmotion
    # An empty field means the default database of the preferences' folder.
    with pytest.raises(RuntimeError, match=r"eigenmotion/databases/library\.sqlite: no such motion "
                                           r"database file"):
        bpy.ops.eigenmotion.inspect_database()
    bad = tmp_path / "junk.sqlite"
    bad.write_text("junk" * 100)
    settings.database_path = str(bad)
    with pytest.raises(RuntimeError, match=r"not an Eigenmotion motion database \(not an SQLite file\)"):
        bpy.ops.eigenmotion.inspect_database()
    assert "not an SQLite file" in settings.database_status
    assert cli.main(["info", str(bad)]) == 2
    assert "eigenmotion: error:" in capsys.readouterr().err


def test_unregister_and_register_again(registered):
    bpy = registered
    eigenmotion.unregister()
    assert not hasattr(bpy.types.Scene, "eigenmotion")
    assert not hasattr(bpy.types, "EIGENMOTION_PT_main")
    eigenmotion.register()
    assert hasattr(bpy.types.Scene, "eigenmotion")
