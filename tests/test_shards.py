"""Sharded builds (issue 18): shards of a build, merged, equal the one-machine build."""

import shutil

import cv2
import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import MotionDatabase
from eigenmotion.core.footage.service import capture_video

OPTIONS = ["--actions", "walk,fall,wave_one_hand", "--azimuths", "4", "--elevations", "0,30",
           "--resolution", "96", "--quiet"]


def _build(path, *extra):
    assert cli.main(["build", "--out", str(path), *OPTIONS, *extra]) == 0


@pytest.fixture(scope="module")
def built(registered, tmp_path_factory):
    folder = tmp_path_factory.mktemp("shards")
    _build(folder / "one.sqlite")
    for i in range(3):
        _build(folder / f"shard{i}.sqlite", "--shard", f"{i}/3")
    registered.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    return folder


def test_merged_shards_are_the_one_machine_build(built, render_footage, tmp_path):
    shards = [built / f"shard{i}.sqlite" for i in (2, 0, 1)]          # any order
    merged = tmp_path / "merged.sqlite"
    assert cli.main(["merge", *map(str, shards), "--out", str(merged)]) == 0
    with MotionDatabase.load(built / "one.sqlite") as one, MotionDatabase.load(merged) as m:
        assert m.entries == one.entries
        np.testing.assert_array_equal(m.coordinates(), one.coordinates())
        np.testing.assert_array_equal(m.eigenspace.components_, one.eigenspace.components_)
        assert m.threshold == one.threshold and m.motion_thresholds == one.motion_thresholds
        # The stored cells of approximate search: refitted by the merge as the build fits them.
        for a, b in zip(m.index.point_cells(), one.index.point_cells()):
            np.testing.assert_array_equal(getattr(a, "centres_", a), getattr(b, "centres_", b))
    video = tmp_path / "fall.avi"
    render_footage("fall", video, azimuth=40.0)
    plate = cv2.imread(str(video.with_suffix(".plate.png")))
    a, _, _ = capture_video(str(video), str(built / "one.sqlite"), plate=plate)
    b, _, _ = capture_video(str(video), str(merged), plate=plate)
    assert a["segments"] == b["segments"] and a["track"] == b["track"]


def test_shards_of_other_builds_or_missing_shards_are_refused(built, tmp_path, capsys):
    other = tmp_path / "other0.sqlite"
    _build(other, "--shard", "0/3", "--azimuths", "6")
    out = str(tmp_path / "m.sqlite")
    s = [str(built / f"shard{i}.sqlite") for i in range(3)]

    def refused(*argv):
        assert cli.main(["merge", *argv, "--out", out]) == 2
        return capsys.readouterr().err.strip().removeprefix("eigenmotion: error: ")

    assert refused(str(other), s[1], s[2]) == (
        f"{s[1]} was built with other options than {other}: n_azimuths = 4, not 6 (and views)")
    assert refused(s[0], s[1]) == "the shards of a 3-shard build are 0 to 2: missing 2"
    assert refused(s[0], s[1], s[1], s[2]) == \
        "the shards of a 3-shard build are 0 to 2: given twice 1"
    assert refused(str(built / "one.sqlite")) == (
        f"{built / 'one.sqlite'}: not an Eigenmotion build shard (build one with "
        f"`build --shard I/N`)")
    copy = tmp_path / "shard0.sqlite"
    shutil.copy(s[0], copy)
    assert cli.main(["merge", str(copy), s[1], s[2], "--out", str(copy)]) == 2
    assert "is the build shard this command reads" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["build", "--out", out, "--shard", "3/3"])
    assert "shard 3/3: I must be 0 to N - 1" in capsys.readouterr().err


def test_a_build_on_a_local_ray_cluster_is_the_one_machine_build(built, tmp_path, capsys):
    """A real local Ray cluster (started and stopped by the build): two shards as Ray
    tasks, each an `eigenmotion build --shard` process, merged."""
    ray = pytest.importorskip("ray", reason="ray is in requirements.txt: pip install -r it")
    out = tmp_path / "ray.sqlite"
    assert cli.main(["build", "--out", str(out), *OPTIONS, "--ray", "--shards", "2"]) == 0
    assert not ray.is_initialized()
    with MotionDatabase.load(built / "one.sqlite") as one, MotionDatabase.load(out) as m:
        assert m.entries == one.entries
        # To float32 rounding, not bit for bit: the shards are filmed in Ray's workers and
        # merged here, but where BLAS runs with another thread count its sums round
        # differently (a Ray build of the default library moved coordinates by 3.4e-8).
        np.testing.assert_allclose(m.coordinates(), one.coordinates(), rtol=0, atol=1e-5)
        assert m.motion_thresholds == pytest.approx(one.motion_thresholds, rel=1e-6, abs=0)
    capsys.readouterr()
    assert cli.main(["build", "--out", str(out), *OPTIONS, "--ray", "--shard", "0/2"]) == 2
    assert "--ray runs every shard itself: give --shards N, not --shard" in capsys.readouterr().err
