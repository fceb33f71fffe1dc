"""core/ is a numeric library: it must never import Blender modules."""

import ast
import pathlib

import pytest

CORE = pathlib.Path(__file__).resolve().parents[1] / "core"
FORBIDDEN = {"bpy", "mathutils", "bmesh", "gpu", "bpy_extras", "bl_math", "aud", "idprop"}


def imported_roots(source):
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module.split(".")[0]
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", ""))
              in ("import_module", "__import__") and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            yield node.args[0].value.split(".")[0]


@pytest.mark.parametrize("path", sorted(CORE.rglob("*.py")),
                         ids=lambda p: p.relative_to(CORE).as_posix())
def test_core_module_imports_no_blender(path):
    bad = sorted(set(imported_roots(path.read_text())) & FORBIDDEN)
    assert not bad, f"{path.relative_to(CORE)} imports {bad}"


def test_checker_catches_blender_imports():
    src = "import bpy\nfrom mathutils import Vector\nimport importlib\nimportlib.import_module('gpu')\n"
    assert set(imported_roots(src)) & FORBIDDEN == {"bpy", "mathutils", "gpu"}


def test_core_has_modules():
    assert len(list(CORE.rglob("*.py"))) >= 8
