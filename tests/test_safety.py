"""Nothing lost (issue 17): one writer at a time, outputs never aimed at inputs, links and
modes kept, no leftovers, every bad input named. Runs on generated footage and the
synthetic database: no Blender, no shared data."""

import hashlib
import os
import pathlib
import shutil
import stat
import subprocess
import sys
import threading
import time

import cv2
import numpy as np
import pytest

from eigenmotion import cli
from eigenmotion.core import MotionDatabase
from eigenmotion.core.footage.entries import list_takes
from eigenmotion.core.safe_write import remove_stale_temps
from eigenmotion.core.writer_lock import WriterLock
from tools.generated_footage import write_footage

REPO = pathlib.Path(__file__).resolve().parents[1]
LAUNCHER = REPO / "eigenmotion"


def digest(path):
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


@pytest.fixture
def db(saved_synthetic_db, tmp_path):
    path = tmp_path / "db.sqlite"
    shutil.copy(saved_synthetic_db, path)
    return path


@pytest.fixture(scope="module")
def footage(tmp_path_factory):
    folder = tmp_path_factory.mktemp("footage")
    return {m: write_footage(folder / f"{m}.avi", m) for m in ("walk", "jump")}


def run(*args):
    """The CLI in a process of its own: (exit status, stdout, stderr)."""
    done = subprocess.run([str(LAUNCHER), *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=REPO)
    return done.returncode, done.stdout, done.stderr


def main(argv):
    return cli.main([str(a) for a in argv])


def error_of(capsys, argv):
    """Exit status 2 and the message of the one ``eigenmotion: error:`` line, the last
    line of ``cli.main(argv)``'s stderr (a wait for another writer may be said before)."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert lines[-1].startswith("eigenmotion: error: ") and "Traceback" not in err, err
    assert sum(line.startswith("eigenmotion: error: ") for line in lines) == 1, err
    return lines[-1][len("eigenmotion: error: "):]


# -- one writer at a time ---------------------------------------------------------------

def test_two_writers_at_once_keep_both_takes(db, footage):
    """Both writers are started while the test holds the lock, so both read the file at
    about the same moment once it is free: without a lock one run's take was lost."""
    (walk, walk_plate), (jump, jump_plate) = footage["walk"], footage["jump"]
    gate = WriterLock(db)
    assert gate.try_acquire()
    procs = [subprocess.Popen([str(LAUNCHER), "add-footage", str(video), "--db", str(db),
                               "--motion", motion, "--plate", str(plate)], cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for video, plate, motion in ((walk, walk_plate, "walk"), (jump, jump_plate, "jump"))]
    time.sleep(4.0)
    gate.release()
    outs = [p.communicate(timeout=300) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    assert all("waiting for process" in out for out, _ in outs), outs
    takes = list_takes(MotionDatabase.load(db))
    assert sorted(t["motion"] for t in takes) == ["jump", "walk"]   # neither run lost
    assert sorted(t["take"] for t in takes) == [0, 1]
    assert sorted(p.name for p in db.parent.iterdir()) == ["db.sqlite"]   # no lock, no temp


def test_a_second_writer_waits_then_refuses_and_readers_go_on(db, footage, capsys):
    walk, plate = footage["walk"]
    before = digest(db)
    with WriterLock(db) as lock:
        assert lock.try_acquire()
        message = error_of(capsys, ["add-footage", walk, "--db", db, "--motion", "walk",
                                    "--wait", "0"])
        assert message == (f"{db} is being written by process {os.getpid()}; gave up after "
                           f"waiting 0 s, nothing was written (try again when it finishes, or "
                           f"give a longer --wait)")
        assert error_of(capsys, ["remove-footage", "0", "--db", db, "--wait", "0.3"]).startswith(
            f"{db} is being written by process {os.getpid()}; gave up after waiting 0.3 s")
        # A reader needs no lock.
        assert cli.main(["capture", str(walk), "--db", str(db), "--plate", str(plate),
                         "--quiet"]) == 0
        assert cli.main(["info", str(db)]) == 0
    assert digest(db) == before
    # Released after a second: the waiting writer then runs.
    holder = WriterLock(db)
    assert holder.try_acquire()
    threading.Timer(1.0, holder.release).start()
    t0 = time.monotonic()
    assert cli.main(["add-footage", str(walk), "--db", str(db), "--motion", "walk", "--plate",
                     str(plate), "--wait", "30"]) == 0
    assert time.monotonic() - t0 >= 0.9
    assert "waiting for process" in capsys.readouterr().out
    assert len(list_takes(MotionDatabase.load(db))) == 1


def test_a_killed_writer_leaves_no_lock(db, capsys):
    code = ("import os, sys, time; sys.path.insert(0, sys.argv[1]);"
            "from tools.package_alias import load_package; load_package();"
            "from eigenmotion.core.writer_lock import WriterLock;"
            "assert WriterLock(sys.argv[2]).try_acquire(); print('locked', flush=True);"
            "time.sleep(60)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(REPO), str(db)],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked"
        assert not WriterLock(db).try_acquire()
    finally:
        proc.kill()   # kill -9: no release ran
        proc.wait()
    lock = WriterLock(db)
    assert lock.try_acquire()   # the system dropped the dead process's lock
    lock.release()


# -- outputs --------------------------------------------------------------------------

def test_capture_outputs_are_refused_before_any_work(db, footage, tmp_path, capsys):
    walk, plate = footage["walk"]
    before = digest(db)
    base = ["capture", walk, "--db", db, "--plate", plate, "--quiet"]
    assert error_of(capsys, base + ["--json", db]) == \
        f"--json {str(db)!r} is the database this command reads; write it to another file"
    assert error_of(capsys, base + ["--json", walk]) == \
        f"--json {str(walk)!r} is the video this command reads; write it to another file"
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes\n")
    assert error_of(capsys, base + ["--json", notes]) == (
        f"--json {str(notes)!r} exists and is not a capture JSON file; not replaced (remove it "
        f"or choose another name)")
    assert error_of(capsys, base + ["--json", tmp_path]) == \
        f"--json {str(tmp_path)!r} is a folder: give a file name in it"
    missing = tmp_path / "no" / "out.json"
    assert error_of(capsys, base + ["--json", missing]) == \
        f"cannot write --json {str(missing)!r}: folder {str(missing.parent)!r} does not exist"
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o555)
    try:
        assert error_of(capsys, base + ["--json", locked / "out.json"]) == (
            f"cannot write --json {str(locked / 'out.json')!r}: folder {str(locked)!r} is "
            f"read-only")
    finally:
        locked.chmod(0o755)
    assert error_of(capsys, base + ["--bvh", tmp_path / "x.bvh"]) == \
        "--blend and --bvh save the keyed result: give --armature too"
    assert error_of(capsys, base + ["--armature", "Rig"]) == (
        "--armature keys the capture onto a rig, but nothing would keep the result: give "
        "--blend FILE (the keyed .blend) and/or --bvh FILE")
    assert error_of(capsys, base + ["--armature", "Rig", "--bvh", notes]) == (
        f"--bvh {str(notes)!r} exists and is not a BVH file; not replaced (remove it or choose "
        f"another name)")
    assert error_of(capsys, base + ["--armature", "Rig", "--blend", db]) == \
        f"--blend {str(db)!r} is the database this command reads; write it to another file"
    scene = tmp_path / "scene.blend"
    scene.write_bytes(b"BLENDER-v300" + bytes(100))
    assert error_of(capsys, base + ["--armature", "Rig", "--open", scene, "--blend", scene]) == \
        f"--blend {str(scene)!r} is the opened .blend file this command reads; write it to " \
        f"another file"
    assert error_of(capsys, base + ["--armature", "Rig", "--bvh", tmp_path / "a.bvh",
                                    "--blend", tmp_path / "a.bvh"]) == \
        f"--bvh and --blend name one file, {str(tmp_path / 'a.bvh')!r}"
    assert digest(db) == before and notes.read_text() == "my notes\n"
    # A capture JSON is replaced by the next one.
    out = tmp_path / "out.json"
    assert main(base + ["--json", out]) == 0
    assert main(base + ["--json", out]) == 0


def test_writes_keep_links_modes_and_the_umask(db, footage, tmp_path):
    walk, plate = footage["walk"]
    real = tmp_path / "store" / "real.sqlite"
    real.parent.mkdir()
    shutil.move(db, real)
    link = tmp_path / "link.sqlite"
    link.symlink_to(real)
    real.chmod(0o600)
    assert cli.main(["add-footage", str(walk), "--db", str(link), "--motion", "walk", "--plate",
                     str(plate), "--quiet"]) == 0
    assert link.is_symlink() and link.resolve() == real      # the link still points there
    assert len(list_takes(MotionDatabase.load(real))) == 1    # and its target was updated
    assert stat.S_IMODE(real.stat().st_mode) == 0o600
    assert cli.main(["remove-footage", "0", "--db", str(link)]) == 0
    assert stat.S_IMODE(real.stat().st_mode) == 0o600 and list_takes(MotionDatabase.load(real)) == []
    old = os.umask(0o027)
    try:
        out = tmp_path / "new.json"
        assert cli.main(["capture", str(walk), "--db", str(real), "--plate", str(plate),
                         "--quiet", "--json", str(out)]) == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o640     # the umask's, not 0600
    finally:
        os.umask(old)
    out.chmod(0o604)
    assert cli.main(["capture", str(walk), "--db", str(real), "--plate", str(plate), "--quiet",
                     "--json", str(out)]) == 0
    assert stat.S_IMODE(out.stat().st_mode) == 0o604
    real.chmod(0o444)
    try:
        assert cli.main(["add-footage", str(walk), "--db", str(link), "--motion", "walk"]) == 2
    finally:
        real.chmod(0o644)


def test_a_crashed_writers_temp_files_are_removed_by_the_next_write(db, footage):
    walk, plate = footage["walk"]
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = [db.with_name(f".db.sqlite.{dead.pid}.tmp"),
             db.with_name(f".db.sqlite.{dead.pid}.tmp-journal")]
    live = db.with_name(f".db.sqlite.{os.getppid()}.tmp")   # a running process: kept
    other = db.with_name(".db.sqlite.notes.tmp")               # not of the pattern: kept
    for path in (*stale, live, other):
        path.write_bytes(b"x" * 1000)
    assert cli.main(["add-footage", str(walk), "--db", str(db), "--motion", "walk", "--plate",
                     str(plate), "--quiet"]) == 0
    assert not any(p.exists() for p in stale) and live.exists() and other.exists()
    assert remove_stale_temps(db) == []


# -- messages ---------------------------------------------------------------------------

def test_capture_ranges_and_values_are_named(db, footage, tmp_path, capsys):
    walk, plate = footage["walk"]
    base = ["capture", walk, "--db", db, "--plate", plate, "--quiet"]
    assert error_of(capsys, base + ["--start", "80", "--end", "40"]) == \
        f"{walk}: the frame range 80-40 is inverted (it ends before it starts)"
    assert error_of(capsys, base + ["--start", "500"]) == \
        f"{walk}: the range starts at frame 500, after the clip's last frame 89 (frames 0-89)"
    for argv, message in ((["--start", "-50"], "argument --start: frames count from 0, got -50"),
                          (["--threshold", "-1"],
                           "argument --threshold: the threshold must be a positive distance, "
                           "got -1"),
                          (["--threshold", "nan"],
                           "argument --threshold: the threshold must be a positive distance, "
                           "got nan")):
        with pytest.raises(SystemExit) as info:
            main(base + argv)
        err = capsys.readouterr().err.strip().splitlines()
        assert info.value.code == 2 and err[-1] == f"eigenmotion: error: {message}"   # one form
    assert error_of(capsys, ["capture", walk, "--db", tmp_path]) == \
        f"{tmp_path}: is a folder, not a motion database file"
    short, _ = write_footage(tmp_path / "short.avi", n=2)
    assert error_of(capsys, ["capture", short, "--db", db]) == \
        "the footage is too short: 2 frames, need at least 30"
    assert main(base[:-1] + ["--start", "10", "--end", "60"]) == 0
    assert "frames 10-60 (51 frames, 2.0 s)" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        cli.main(["capture", "--help"])
    assert "(default: None)" not in capsys.readouterr().out


def test_a_truncated_video_says_how_much_was_decoded(db, footage, tmp_path, capsys):
    walk, plate = footage["walk"]
    data = walk.read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: len(data) * 2 // 3])   # the header still says 90 frames
    assert cli.main(["capture", str(cut), "--db", str(db), "--plate", str(plate), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.startswith(f"eigenmotion: warning: {cut}: decoded ") and \
        " of 90 frames (0-89): the file ends early (truncated or damaged?)" in err


def test_an_image_sequence_of_two_sizes_is_named(db, tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    for i in range(40):
        size = (120, 160) if i < 20 else (240, 320)
        cv2.imwrite(str(folder / f"{i:04d}.png"), np.full((*size, 3), 80 + i, np.uint8))
    message = (f"{folder / '0020.png'}: the image is 320x240, but the sequence's first, "
               f"0000.png, is 160x120: every frame of a sequence must have one size")
    assert error_of(capsys, ["capture", folder, "--db", db]) == message
    assert error_of(capsys, ["add-footage", folder, "--db", db, "--motion", "walk"]) == message


def test_labels_and_names_are_checked(db, footage, tmp_path, capsys):
    walk, _ = footage["walk"]
    before = digest(db)
    assert error_of(capsys, ["add-footage", walk, "--db", db, "--motion", "walk\ntake 99"]) == \
        "entry motion 'walk\\ntake 99' holds control characters"
    with pytest.raises(SystemExit) as info:
        cli.main(["add-footage", str(walk), "--db", str(db), "--motion", "walk",
                  "--frames", "80-40"])
    assert info.value.code == 2
    assert "argument --frames: frames 80-40 are inverted: give A-B with A <= B" in \
        capsys.readouterr().err
    latin = tmp_path / "latin.csv"
    latin.write_bytes("video,motion,start,end\ncaf\xe9.avi,walk,1,20\n".encode("latin-1"))
    assert error_of(capsys, ["add-footage", "--db", db, "--csv", latin]) == \
        f"{latin}: not UTF-8 text (byte 26 is 0xe9); save the CSV as UTF-8"
    good = tmp_path / "good.csv"
    good.write_text("video,motion,start,end\nwalk.avi,walk,1,20\n")
    assert error_of(capsys, ["add-footage", "--db", db, "--csv", good, "--columns",
                             "video={room"]) == (
        "--columns: the format of 'video', '{room', is malformed (expected '}' before end of "
        "string)")
    assert error_of(capsys, ["add-footage", "--db", db, "--csv", good, "--columns",
                             "video={0}"]) == (
        "--columns: the format of 'video', '{0}', must name columns in braces, like {video}; "
        "got {0}")
    assert error_of(capsys, ["add-footage", "--db", db, "--csv", tmp_path]) == \
        f"{tmp_path}: is a folder, not a CSV file"
    blank = tmp_path / "blank.csv"
    blank.write_text("video,motion,start,end\n,walk,1,20\n")
    assert error_of(capsys, ["add-footage", "--db", db, "--csv", blank]) == "row 2: no video named"
    fifo = tmp_path / "pipe.sqlite"
    os.mkfifo(fifo)
    assert error_of(capsys, ["info", fifo]) == \
        f"{fifo}: not a regular file, not a motion database file"
    assert digest(db) == before
