"""capture-batch (issue 18): a folder or list of videos, one JSON each, resumable, on Ray
too (a real local cluster)."""

import json
import math

import pytest

from eigenmotion import cli
from tools.generated_footage import write_footage


@pytest.fixture(scope="module")
def archive(tmp_path_factory):
    folder = tmp_path_factory.mktemp("archive")
    for motion in ("walk", "jump"):
        write_footage(folder / f"{motion}.avi", motion)
    (folder / "broken.mp4").write_bytes(b"not a video")
    return folder


def _batch(capsys, *argv):
    code = cli.main(["capture-batch", *map(str, argv)])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_folder_is_captured_once_and_a_second_run_resumes(archive, saved_synthetic_db,
                                                             tmp_path, capsys):
    out = tmp_path / "json"
    out.mkdir()
    code, text, err = _batch(capsys, archive, "--db", saved_synthetic_db, "--out", out)
    assert code == 2 and "eigenmotion: error: 1 of 3 videos failed (see the table)" in err
    assert "3 videos: 2 captured, 0 already done (skipped), 1 failed" in text
    assert "broken.mp4: cannot open this video (unknown format or codec)" in text
    assert sorted(p.name for p in out.iterdir()) == ["jump.json", "walk.json"]
    walk = json.loads((out / "walk.json").read_text())
    assert walk["video"] == str(archive / "walk.avi") and walk["segments"]
    before = (out / "walk.json").stat().st_mtime_ns
    code, text, _ = _batch(capsys, archive, "--db", saved_synthetic_db, "--out", out)
    assert "3 videos: 0 captured, 2 already done (skipped), 1 failed" in text
    assert (out / "walk.json").stat().st_mtime_ns == before


def test_a_list_is_checked_before_any_capture(archive, saved_synthetic_db, tmp_path, capsys):
    (tmp_path / "a").mkdir()
    listed = tmp_path / "list.csv"
    listed.write_text(f"video,start,end\n{archive / 'walk.avi'},0,59\n"
                      f"{tmp_path / 'a' / 'walk.avi'},,\n")
    out = tmp_path / "json"
    out.mkdir()
    code, _, err = _batch(capsys, listed, "--db", saved_synthetic_db, "--out", out)
    assert code == 2 and err.strip() == (f"eigenmotion: error: {archive / 'walk.avi'} and "
                                         f"{tmp_path / 'a' / 'walk.avi'} would both write "
                                         f"walk.json: rename one")
    listed.write_text(f"video,start,end\n{archive / 'walk.avi'},0,59\n")
    code, text, _ = _batch(capsys, listed, "--db", saved_synthetic_db, "--out", out)
    assert code == 0 and json.loads((out / "walk.json").read_text())["frame_count"] == 60
    code, _, err = _batch(capsys, listed, "--db", saved_synthetic_db, "--out", tmp_path / "no")
    assert code == 2 and f"--out {str(tmp_path / 'no')!r}: no such folder (make it first)" in err


def _same(a, b, rel=1e-5):
    """Whether two JSON values are equal, floats to ``rel`` of each other."""
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=rel)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k], rel) for k in a)
    return a == b


def test_on_a_local_ray_cluster_the_jsons_are_the_same(archive, saved_synthetic_db, tmp_path,
                                                       capsys):
    pytest.importorskip("ray", reason="ray is in requirements.txt: pip install -r it")
    here, there = tmp_path / "here", tmp_path / "ray"
    here.mkdir()
    there.mkdir()
    _batch(capsys, archive, "--db", saved_synthetic_db, "--out", here)
    code, text, _ = _batch(capsys, archive, "--db", saved_synthetic_db, "--out", there, "--ray",
                           "--search", "approximate")
    assert code == 2 and "3 videos: 2 captured, 0 already done (skipped), 1 failed" in text
    for name in ("walk.json", "jump.json"):
        a, b = (json.loads((d / name).read_text()) for d in (here, there))
        # The workers searched as asked: approximately, over the database's one k-means
        # cell (112 entries), which probes every cell and so finds the exact answer.
        assert (a["search"], b["search"]) == ("exact", "approximate")
        # The same to float rounding: Ray's workers run BLAS on one thread, this process on
        # every core, and a matrix product summed in another order can differ in its last bit.
        assert _same(a["segments"], b["segments"]) and a["track"] == b["track"]


def test_approximate_search_probing_every_cell_captures_as_exact(archive, saved_synthetic_db,
                                                                  tmp_path, capsys):
    from eigenmotion.core import InputError, MotionDatabase
    from eigenmotion.core.footage.capture import CaptureAnalyzer
    from eigenmotion.core.footage.service import capture_video

    video = archive / "walk.avi"
    with MotionDatabase.load(saved_synthetic_db) as db:
        assert db.index.stored_cell_count() == 1
        exact, _, _ = capture_video(str(video), db)
        approx, _, _ = capture_video(str(video), db, search="approximate")
        with pytest.raises(InputError, match="mode must be 'exact' or 'approximate', got 'fast'"):
            CaptureAnalyzer(db, 30.0, search="fast")
    assert approx.pop("search") == "approximate" and exact.pop("search") == "exact"
    assert approx == exact
    with pytest.raises(SystemExit) as info:   # argparse's own usage error
        cli.main(["capture", str(video), "--db", str(saved_synthetic_db), "--search", "fast"])
    assert info.value.code == 2
    assert "argument --search: invalid choice: 'fast' (choose from 'exact', 'approximate')" \
        in capsys.readouterr().err


def test_a_file_without_cells_is_searched_approximately_with_a_warning(archive, saved_synthetic_db,
                                                                       tmp_path):
    import shutil
    import sqlite3

    from eigenmotion.core import MotionDatabase
    from eigenmotion.core.footage.service import capture_video

    old = tmp_path / "schema3.sqlite"   # as schema 3 wrote it: no k-means cells
    shutil.copy(saved_synthetic_db, old)
    with sqlite3.connect(old) as conn:
        conn.execute("DELETE FROM arrays WHERE name IN ('cell_centres', 'point_cells')")
        conn.execute("UPDATE meta SET value = '3' WHERE name = 'schema_version'")
    conn.close()
    video = str(archive / "walk.avi")
    with MotionDatabase.load(old) as db:
        exact, _, _ = capture_video(video, db)
        assert "warnings" not in exact and db.index.stored_cell_count() is None  # none fitted
        approx, _, _ = capture_video(video, db, search="approximate")
    (note,) = approx["warnings"]
    assert note.startswith(f"{old}: stores no k-means cells (an older schema), so approximate "
                           f"search fitted them first (") and note.endswith("build it again to store them")
    assert approx["segments"] == exact["segments"]   # one cell: every cell probed
