"""Shared fixtures. The repo root is imported as the package ``eigenmotion``."""

import os
import pathlib
import tempfile

import numpy as np
import pytest

from tools.package_alias import load_package

load_package()

# Blender's user folders (preferences, the default database folder) go to a scratch
# directory, never the developer's home; set before anything imports bpy.
os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="eigenmotion-user-"))

REPO = pathlib.Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def synthetic_db_inputs():
    """Templates and entries of 7 synthetic motions × 8 azimuths × 2 elevations."""
    from eigenmotion.core import Entry, MotionTemplate
    from eigenmotion.core.generated.synthetic import MOTIONS, render_clip

    mt = MotionTemplate(size=32)
    templates, entries = [], []
    for motion in MOTIONS:
        for az in range(0, 360, 45):
            for el in (0.0, 30.0):
                clip = render_clip(motion, 20, az, el, shape=(120, 160))
                templates.append(mt.transform(clip))
                entries.append(Entry(motion, f"{motion}_action", 1, 20, 24.0, float(az), el))
    return mt, np.stack(templates), entries


@pytest.fixture(scope="session")
def registered():
    """bpy with the eigenmotion package registered once for the session."""
    bpy = pytest.importorskip("bpy", reason="the bpy module is not installed (make setup)")
    import eigenmotion

    eigenmotion.register()
    yield bpy
    eigenmotion.unregister()


@pytest.fixture
def blend(registered):
    """A fresh empty blend file for every test (factory startup, no user prefs)."""
    bpy = registered
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    yield bpy
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)


@pytest.fixture(scope="session")
def saved_synthetic_db(tmp_path_factory, synthetic_db_inputs):
    from eigenmotion.core import build_database

    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt)
    return db.save(tmp_path_factory.mktemp("db") / "synthetic.sqlite")


CAPTURE_MOTIONS = ("pick_up", "walk", "fall", "sit_down", "wave_one_hand")


@pytest.fixture
def render_footage(registered):
    """Render avatar footage: ``render_footage(motion, path, azimuth, elevation) -> (n, first)``.

    Heavy body, textured room, sensor noise; the clean plate is written as
    ``<path>.plate.png`` (see ``tools/avatar_footage.py``).
    """
    from tools.avatar_footage import render_avatar_footage

    def render(motion, path, azimuth=15.0, elevation=15.0, **camera):
        # camera: distance, target (see render_avatar_footage)
        n, (first, _) = render_avatar_footage(motion, path, azimuth, elevation, **camera)
        return n, first
    return render


@pytest.fixture(scope="module")
def capture_db(registered, tmp_path_factory):
    """A small database of CAPTURE_MOTIONS on the default ring (12 azimuths x 2 elevations)."""
    from eigenmotion import cli

    path = tmp_path_factory.mktemp("capture") / "small.sqlite"
    assert cli.main(["build", "--out", str(path), "--actions", ",".join(CAPTURE_MOTIONS),
                     "--azimuths", "12", "--elevations", "0,30", "--resolution", "128",
                     "--quiet"]) == 0
    registered.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return path


_EXIT_STATUS = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["code"] = int(exitstatus)


def pytest_unconfigure(config):
    """The bpy module of Blender 4.x can crash while Python shuts down (exit code 139)
    after every test has run; leave with pytest's own status instead."""
    import sys

    bpy = sys.modules.get("bpy")
    if bpy is not None and bpy.app.version < (5, 0, 0) and "code" in _EXIT_STATUS:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS["code"])
