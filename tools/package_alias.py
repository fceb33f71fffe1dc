"""Import the repository root as the package ``eigenmotion``.

In Blender the extension is the package ``bl_ext.<repo>.eigenmotion``; in a
source checkout the folder may have any name. Tests, benchmarks and the
``./eigenmotion`` launcher all go through this one loader so that there is a
single copy of every module (and of every exception class) in the process.
"""

import importlib.util
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = "eigenmotion"


def load_package():
    """Return the ``eigenmotion`` package, importing it from the repo root once."""
    if PACKAGE in sys.modules:
        return sys.modules[PACKAGE]
    spec = importlib.util.spec_from_file_location(
        PACKAGE, ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules[PACKAGE] = module
    spec.loader.exec_module(module)
    return module
