"""Footage → silhouettes: the background model on generated and real (Le2i) footage."""

import cv2
import numpy as np
import pytest
from conftest import SHARED_DATA

from eigenmotion.core import InputError
from eigenmotion.core.footage.silhouettes import silhouettes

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
    # ...and once they walk off, the seat they left is a ghost that clip avoids.
    seat_after = (slice(45, 95), slice(30, 44))
    assert (clip[140][seat_after] > 0).mean() < 0.05
    ghost = (head[140][seat_after] > 0).mean()
    walker = (clip[140][:, 110:125] > 0).mean()
    assert ghost > 0.5 or (head[140][:, 110:125] > 0).mean() < walker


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
    from eigenmotion.core.footage.silhouettes import read_plate

    junk = tmp_path / "plate.png"
    junk.write_bytes(b"not a picture")
    with pytest.raises(InputError, match=r"plate.png: cannot read the background plate image"):
        read_plate(junk)
    with pytest.raises(InputError, match=r"^//plate.png: cannot read the background plate image"):
        read_plate(junk, shown="//plate.png")
    video = sitter_video(tmp_path / "sitter.avi", n=20, still=5)
    assert cli.main(["capture", str(video), "--db", "unused.sqlite", "--plate", str(junk)]) == 2
