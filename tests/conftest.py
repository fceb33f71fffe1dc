"""Shared fixtures. The repo root is imported as the package ``eigenmotion``."""

import pathlib

import numpy as np
import pytest

from tools.package_alias import load_package

load_package()

REPO = pathlib.Path(__file__).resolve().parents[1]
SHARED_DATA = REPO.parent / "shared" / "data"


@pytest.fixture
def rng():
    return np.random.default_rng(1234)


@pytest.fixture(scope="session")
def synthetic_db_inputs():
    """Templates and entries of 7 synthetic motions × 8 azimuths × 2 elevations."""
    from eigenmotion.core import Entry, MotionTemplate
    from eigenmotion.core.synthetic import MOTIONS, render_clip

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
