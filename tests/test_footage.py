"""Footage → silhouettes: the background model on generated and real (Le2i) footage."""

import threading

import cv2
import numpy as np
import pytest
from conftest import SHARED_DATA

from eigenmotion.core import InputError
from eigenmotion.core.footage.extractor import MIN_AREA, SilhouetteExtractor
from eigenmotion.core.footage.silhouettes import silhouettes
from eigenmotion.core.footage.video import iter_frames, sample_frames, to_width

LE2I = SHARED_DATA / "le2i"


def sitter_video(path, n=150, still=60, fps=25.0):
    """A dark 'person' sits still at the left for ``still`` frames, then walks right."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (160, 120))
    room = cv2.GaussianBlur(np.random.default_rng(5).integers(90, 220, (120, 160, 3))
                            .astype(np.uint8), (0, 0), 2)
    for t in range(n):
        frame = room.copy()
        x = 30 if t < still else 30 + (t - still)
        cv2.rectangle(frame, (x, 40), (x + 14, 100), (25, 25, 25), -1)
        writer.write(frame)
    writer.release()
    return path


def test_person_still_at_the_start_is_seen_and_leaves_no_ghost(tmp_path):
    video = sitter_video(tmp_path / "sitter.avi")
    clip = dict(silhouettes(str(video)))
    head = dict(silhouettes(str(video), bootstrap="head"))
    seat = (slice(45, 95), slice(32, 42))  # inside the rectangle while it sits
    # Started from frames spread over the whole clip, the plate does not hold the sitter.
    assert (clip[30][seat] > 0).mean() > 0.9
    # Started from the first 4 s only, the sitter is part of the background...
    assert (head[30][seat] > 0).mean() < 0.1
    # ...and once they walk off, the seat they left is a ghost that clip avoids; the
    # head start has it, but of the two blobs the tracker follows the one that moves.
    seat_after = (slice(45, 95), slice(30, 44))
    assert (clip[140][seat_after] > 0).mean() < 0.05
    walker = (clip[140][:, 110:125] > 0).mean()
    assert walker > 0.3 and (head[140][:, 110:125] > 0).mean() >= 0.9 * walker


def test_bootstrap_choice_is_checked(tmp_path):
    video = sitter_video(tmp_path / "sitter.avi", n=20, still=5)
    with pytest.raises(InputError, match="bootstrap must be 'clip' or 'head', got 'tail'"):
        next(silhouettes(str(video), bootstrap="tail"))


@pytest.mark.skipif(not LE2I.is_dir(), reason=f"Le2i footage not found at {LE2I}")
@pytest.mark.parametrize("number", [1, 5])
def test_real_room_silhouettes_follow_the_annotated_person(number):
    """Coffee room: up to the end of the fall the silhouette is the annotated person.

    (Afterwards a person who lies still for half the clip is absorbed by the
    running median: a known limit, see the README.)"""
    video = LE2I / "Coffee_room_01" / "Videos" / f"video ({number}).mp4"
    lines = (LE2I / "Coffee_room_01" / "Annotation_files" / f"video ({number}).txt"
             ).read_text().split()
    fall_end = int(lines[1]) - 1
    boxes = {}
    for line in lines[2:]:
        frame, _, x1, y1, x2, y2 = (int(v) for v in line.split(","))
        if x2 > x1 and y2 > y1 and frame - 1 <= fall_end:
            boxes[frame - 1] = (x1 // 2, y1 // 2, x2 // 2, y2 // 2)  # 320 → 160 px wide
    inside = []
    for i, mask in silhouettes(str(video)):
        if i in boxes and mask.any():
            x1, y1, x2, y2 = boxes[i]
            m = mask > 0
            inside.append(m[max(0, y1 - 6):y2 + 6, max(0, x1 - 6):x2 + 6].sum() / m.sum())
    assert len(inside) > 0.9 * len(boxes)  # someone was found in nearly every annotated frame
    assert np.median(inside) > 0.85  # and it was the annotated person, not furniture


def test_one_decode_when_the_clip_fits_and_two_when_it_does_not(tmp_path):
    """The first pass's frame cache changes the cost, never the silhouettes."""
    video = sitter_video(tmp_path / "sitter.avi")
    cached = [m for _, m in silhouettes(str(video))]
    decoded_twice = [m for _, m in silhouettes(str(video), cache_bytes=1000)]
    assert len(cached) == len(decoded_twice) == 150
    assert all((a == b).all() for a, b in zip(cached, decoded_twice))


def test_unreadable_plate_is_named(tmp_path):
    from eigenmotion import cli
    from eigenmotion.core.footage.video import read_plate

    junk = tmp_path / "plate.png"
    junk.write_bytes(b"not a picture")
    with pytest.raises(InputError, match=r"plate.png: cannot read the background plate image"):
        read_plate(junk)
    with pytest.raises(InputError, match=r"^//plate.png: cannot read the background plate image"):
        read_plate(junk, shown="//plate.png")
    video = sitter_video(tmp_path / "sitter.avi", n=20, still=5)
    assert cli.main(["capture", str(video), "--db", "unused.sqlite", "--plate", str(junk)]) == 2


def room(seed=5, shape=(120, 160)):
    return cv2.GaussianBlur(np.random.default_rng(seed).integers(90, 220, (*shape, 3))
                            .astype(np.uint8), (0, 0), 2)


def write_video(path, frames, fps=25.0):
    h, w = frames[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (w, h))
    for frame in frames:
        writer.write(frame)
    writer.release()
    return path


def person(frame, x, y=40, h=60):
    out = frame.copy()
    cv2.rectangle(out, (x, y), (x + 14, y + h), (25, 25, 25), -1)
    return out


def test_exposure_drift_never_makes_the_whole_frame_a_person(tmp_path):
    """The camera's gain and white balance drift by a third over the clip. No frame's
    silhouette is the room (once most of the picture differs, the frame is an
    event and the background starts again), and the walking person is found at
    the end."""
    bg = room().astype(np.float32)
    frames = []
    for t in range(150):
        gain = np.array([1.0 + 0.3 * t / 149, 1.0 - 0.2 * t / 149, 1.0 + 0.1 * t / 149])
        frames.append(np.clip(person(bg, 20 + t // 2) * gain, 0, 255).astype(np.uint8))
    video = write_video(tmp_path / "drift.avi", frames)
    masks = dict(silhouettes(str(video)))
    assert max((m > 0).mean() for m in masks.values()) < 0.25
    found = [(masks[t] > 0)[45:95, 20 + t // 2 + 2:20 + t // 2 + 12].mean()
             for t in range(130, 150)]
    assert np.median(found) > 0.8


def test_a_lamp_is_light_not_a_person(tmp_path):
    """A lamp switched on at frame 90 lights one side of the room more than the
    other and turns it bluer: gain and shadow tests leave the person alone."""
    lit = room()
    ramp = np.linspace(0.45, 1.0, lit.shape[1])[None, :, None] * [0.8, 0.9, 1.25]
    lamp = (lit.astype(np.float32) * ramp).clip(0, 255).astype(np.uint8)
    frames = [(lit if t < 90 else lamp) if t < 30 else
              person(lit if t < 90 else lamp, t // 2) for t in range(170)]
    video = write_video(tmp_path / "lamp.avi", frames)
    masks = dict(silhouettes(str(video), bootstrap="head", bootstrap_seconds=1.0))
    assert all((masks[t] > 0).mean() < 0.1 for t in range(170))
    found = [(masks[t] > 0)[45:95, t // 2 + 2:t // 2 + 12].mean() for t in range(30, 170)]
    assert min(found) > 0.8


def test_a_whole_frame_change_is_an_event_not_a_person(tmp_path):
    """The camera is bumped at frame 90 (the picture shifts by 8 pixels): that
    frame holds no silhouette, and once the background starts again from the new
    view the walking person is found again."""
    tiles = np.random.default_rng(7).integers(60, 220, (15, 21, 3)).astype(np.uint8)
    wall = np.kron(tiles, np.ones((8, 8, 1), np.uint8))  # a tiled wall, 8-pixel tiles
    lit, bumped = wall[:, :160], wall[:, 8:168]
    frames = [(lit if t < 90 else bumped) if t < 30 else
              person(lit if t < 90 else bumped, t // 2) for t in range(200)]
    video = write_video(tmp_path / "bump.avi", frames)
    masks = dict(silhouettes(str(video), bootstrap="head", bootstrap_seconds=1.0))
    assert not masks[90].any()
    # Never the whole frame; for a second or two the person drags the ghost the new
    # background caught of them, then the tracker follows the one that moves.
    assert all((masks[t] > 0).mean() < 0.25 for t in range(200))
    found = [(masks[t] > 0)[45:95, t // 2 + 2:t // 2 + 12].mean() for t in range(170, 200)]
    assert np.median(found) > 0.8


def hd_walk(seed, n, x, step, corner):
    """A textured 1280x720 wall and ``n`` frames of it with a dark box (the person), its
    top left corner on row 500 at ``x + step * t``, its far corner ``corner`` (dx, dy)
    pixels from it."""
    rng = np.random.default_rng(seed)
    wall = cv2.resize(rng.integers(90, 220, (45, 80, 3)).astype(np.uint8), (1280, 720),
                      interpolation=cv2.INTER_NEAREST)
    frames = []
    for t in range(n):
        frame = wall.copy()
        left = x + step * t
        cv2.rectangle(frame, (left, 500), (left + corner[0], 500 + corner[1]), (25, 25, 25), -1)
        frames.append(frame)
    return wall, frames


def test_a_small_person_in_high_resolution_footage_is_worked_at_more_pixels(tmp_path):
    """1280×720, a person 60 pixels tall: at the default 160-pixel working width they
    would be under 8 pixels, too small to be found at all; the working width is
    raised until they are at least 24 pixels tall, with or without a clean plate."""
    wall, frames = hd_walk(3, 60, x=300, step=6, corner=(18, 60))
    video = write_video(tmp_path / "hd.avi", frames)
    # The same rule with the running background and with a clean plate.
    for plate in (None, wall):
        masks = dict(silhouettes(str(video), plate=plate))
        assert masks[30].shape[1] >= 480
        rows = np.flatnonzero(masks[30].any(axis=1))
        assert rows.size and rows[-1] - rows[0] + 1 >= 20
        assert all(m.shape == masks[0].shape for m in masks.values())
    # With a plate, a person who walks in after the first two seconds is measured on
    # frames read by seeking over the whole clip instead.
    late = write_video(tmp_path / "late.avi", [wall.copy() for _ in range(60)] + frames)
    masks = dict(silhouettes(str(late), plate=wall))
    assert masks[90].shape[1] >= 480 and not masks[10].any()
    rows = np.flatnonzero(masks[90].any(axis=1))
    assert rows.size and rows[-1] - rows[0] + 1 >= 20
    # Footage where the person is big enough keeps the default width.
    assert next(silhouettes(str(write_video(tmp_path / "sd.avi", [person(room(), 20 + t)
                                                                  for t in range(40)]))))[1] \
        .shape[1] == 160


def test_a_small_person_without_a_plate_is_decoded_once_more_not_twice(tmp_path, monkeypatch):
    """Without a plate, the first pass keeps its samples at the probe's width too: a
    person too small to be found at 160 pixels is measured on those (no frame read by
    seeking), the wider plate is made from them, and the clip is decoded once more, as
    it is worked: every frame twice in all (three times before). Oracle: the frames
    each pass decodes, counted where silhouettes reads them."""
    from eigenmotion.core.footage import silhouettes as module

    wall, frames = hd_walk(3, 60, x=300, step=6, corner=(18, 60))
    video = write_video(tmp_path / "hd.avi", frames)
    decoded = []

    def counted(*args, **kwargs):
        for item in iter_frames(*args, **kwargs):
            decoded.append(item[0])
            yield item

    def no_seeking(*args, **kwargs):
        raise AssertionError("a frame was read by seeking")

    monkeypatch.setattr(module, "iter_frames", counted)
    monkeypatch.setattr(module, "sample_frames", no_seeking)
    masks = dict(silhouettes(str(video)))
    assert sorted(decoded) == sorted(list(range(60)) * 2)
    assert masks[30].shape[1] >= 480
    rows = np.flatnonzero(masks[30].any(axis=1))
    assert rows.size and rows[-1] - rows[0] + 1 >= 20


def test_a_person_too_small_for_the_probe_is_worked_at_the_footage_width(tmp_path):
    """With a clean plate the first two seconds are decoded at four times the working
    width to measure the person; one 20 pixels tall in 1280x720 footage is 10 pixels
    there and asks for the footage's own width. Oracle: from the third second on, the
    silhouettes are the extractor's on the footage's own frames (lossless, so exactly),
    every frame once and in order."""
    wall, frames = hd_walk(4, 80, x=301, step=4, corner=(16, 19))
    video = tmp_path / "far.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"FFV1"), 25.0, (1280, 720))
    for frame in frames:
        writer.write(frame)
    writer.release()
    masks = list(silhouettes(str(video), plate=wall))
    assert [i for i, _ in masks] == list(range(80))
    assert all(m.shape == (720, 1280) for _, m in masks)
    own = SilhouetteExtractor(wall, min_area=MIN_AREA * (160 / 1280) ** 2)
    expected = [own(frame) for _, frame in iter_frames(str(video))]
    assert all((masks[t][1] == expected[t]).all() for t in range(50, 80))
    rows = np.flatnonzero(masks[70][1].any(axis=1))
    assert rows.size and 16 <= rows[-1] - rows[0] + 1 <= 24


def test_sample_frames_reads_frames_spread_over_the_range(tmp_path):
    """Seeking, not decoding everything: frame k of the clip is drawn with k pixels lit."""
    frames = []
    for k in range(50):
        frame = np.zeros((24, 64, 3), np.uint8)
        frame[:, :k] = 255
        frames.append(frame)
    video = write_video(tmp_path / "count.avi", frames)
    folder = tmp_path / "seq"
    folder.mkdir()
    for k, frame in enumerate(frames):
        cv2.imwrite(str(folder / f"{k:03d}.png"), frame)
    for source in (video, folder):
        got = sample_frames(source, 10, 40, 4)
        lit = [int(round((f[12, :, 0] > 127).sum())) for f in got]
        assert lit == [10, 20, 30, 40], source


@pytest.mark.parametrize("wanted, size, width", [
    (229, (1280, 720), 256),    # 1280 / 5: a whole factor within 1.5x
    (160, (1280, 720), 160),    # 1280 / 8 already
    (300, (320, 240), 320),     # the footage's own width
    (200, (854, 480), 200),     # no whole factor near: the width asked for
])
def test_a_raised_width_divides_the_footage_by_a_whole_number(wanted, size, width):
    from eigenmotion.core.footage.silhouettes import _whole_factor_width

    assert _whole_factor_width(wanted, *size) == width


def test_a_tiny_blob_is_not_a_person(tmp_path):
    """A 3x3 speck moving over the room (an insect, a reflection: 0.05 % of the frame,
    under the smallest person, 0.2 %) gives no silhouette; beside a person, the person
    is the silhouette."""
    def speck(frame, t):
        out = frame.copy()
        cv2.rectangle(out, (100 + t % 40, 20), (102 + t % 40, 22), (10, 10, 10), -1)
        return out

    alone = write_video(tmp_path / "speck.avi", [speck(room(), t) for t in range(60)])
    assert not any(m.any() for _, m in silhouettes(str(alone)))
    both = write_video(tmp_path / "both.avi",
                       [speck(person(room(), 10 + t // 2), t) for t in range(60)])
    masks = dict(silhouettes(str(both)))
    assert all(not m[15:25, 95:150].any() for m in masks.values())
    assert np.median([(masks[t] > 0)[45:95, 10 + t // 2 + 2:10 + t // 2 + 12].mean()
                      for t in range(30, 60)]) > 0.8


def test_frames_decoded_ahead_are_the_frames_decoded_in_line(tmp_path):
    # The same frames in the same order, whatever the range and step; closing early stops
    # the decoding thread; an unreadable video raises here, with the same message.
    video = sitter_video(tmp_path / "sitter.avi", n=40)
    for start, end, every in ((0, None, 1), (5, 30, 3)):
        ahead = list(iter_frames(str(video), start, end, every, prefetch=4))
        in_line = list(iter_frames(str(video), start, end, every, prefetch=0))
        assert [i for i, _ in ahead] == [i for i, _ in in_line] and len(ahead) > 5
        assert all((a == b).all() for (_, a), (_, b) in zip(ahead, in_line))
        # Shrunk as decoded (on the decoding thread, or in line) = shrunk afterwards.
        for prefetch in (4, 0):
            small = list(iter_frames(str(video), start, end, every, prefetch, width=80))
            assert [i for i, _ in small] == [i for i, _ in in_line]
            assert all(a.shape[1] == 80 and (a == to_width(b, 80)).all()
                       for (_, a), (_, b) in zip(small, in_line))
    frames = iter_frames(str(video), prefetch=2)
    next(frames), next(frames)
    frames.close()
    assert not [t for t in threading.enumerate() if t.name == "eigenmotion-decode"]
    for prefetch in (0, 4):
        with pytest.raises(InputError, match="missing.avi: cannot open this video"):
            list(iter_frames(str(tmp_path / "missing.avi"), prefetch=prefetch))


@pytest.mark.parametrize("width", [160, 256, 394, 427, 229, 640])
def test_shrinking_by_any_factor_stays_an_area_average(width):
    """Oracle: OpenCV's area resampling. By a whole factor it is what ``to_width`` does;
    by any other, halving first then interpolating stays within a grey level of it."""

    rng = np.random.default_rng(0)
    frame = cv2.GaussianBlur(rng.integers(0, 256, (720, 1280, 3), dtype=np.uint8), (0, 0), 4.0)
    got = to_width(frame, width)
    want = cv2.resize(frame, (width, int(round(720 * width / 1280))), interpolation=cv2.INTER_AREA)
    assert got.shape == want.shape and got.dtype == np.uint8
    diff = np.abs(got.astype(int) - want)
    if 1280 % width == 0:
        assert diff.max() == 0
    else:
        assert diff.mean() < 0.5 and diff.max() <= 3
