"""The footage's own lens: EXIF of a JPEG sequence, QuickTime metadata of a phone video.

Oracles: files written here byte by byte as the formats define them (an
EXIF block with FocalLengthIn35mmFilm; an MP4 whose ``moov`` sits after its
media data, as phones write it), and the full frame itself (a 43.27 mm
35 mm-equivalent lens sees 53.1° across a 3:2 picture's width).
"""

import math
import struct

import cv2
import numpy as np
import pytest

from eigenmotion.core.footage.lens import QUICKTIME_KEY, focal_35mm, horizontal_fov
from eigenmotion.core.params import FollowParams
from eigenmotion.core.transfer.performer import field_of_view


def _exif_jpeg(focal):
    """JPEG bytes with an EXIF block: IFD0 → Exif IFD → FocalLengthIn35mmFilm (SHORT)."""
    ok, body = cv2.imencode(".jpg", np.full((24, 32, 3), 128, np.uint8))
    assert ok
    tiff = b"MM" + struct.pack(">HI", 42, 8)
    tiff += struct.pack(">H", 1) + struct.pack(">HHII", 0x8769, 4, 1, 26) + struct.pack(">I", 0)
    tiff += struct.pack(">H", 1) + struct.pack(">HHIHH", 0xA405, 3, 1, focal, 0) + struct.pack(">I", 0)
    app1 = b"Exif\0\0" + tiff
    return body[:2].tobytes() + b"\xff\xe1" + struct.pack(">H", len(app1) + 2) + app1 \
        + body[2:].tobytes()


def _box(kind, payload):
    return struct.pack(">I", 8 + len(payload)) + kind + payload


def _phone_movie(focal, as_text=False):
    """ftyp, mdat, then moov/meta with a keys/ilst pair, as an iPhone writes its metadata."""
    keys = _box(b"keys", struct.pack(">II", 0, 2)
                + struct.pack(">I", 8 + 9) + b"mdta" + b"other.key"
                + struct.pack(">I", 8 + len(QUICKTIME_KEY)) + b"mdta" + QUICKTIME_KEY)
    value = str(focal).encode() if as_text else struct.pack(">f", focal)
    data = _box(b"data", struct.pack(">II", 1 if as_text else 23, 0) + value)
    ilst = _box(b"ilst", struct.pack(">I", 8 + len(data)) + struct.pack(">I", 2) + data)
    meta = _box(b"meta", _box(b"hdlr", b"\0" * 24) + keys + ilst)
    return _box(b"ftyp", b"qt  \0\0\0\0") + _box(b"mdat", b"\0" * 5000) + _box(b"moov", meta)


def test_a_jpeg_sequence_reports_its_35mm_focal_length(tmp_path):
    (tmp_path / "f_0001.jpg").write_bytes(_exif_jpeg(28))
    (tmp_path / "f_0002.jpg").write_bytes(_exif_jpeg(28))
    assert cv2.imread(str(tmp_path / "f_0001.jpg")) is not None    # still a JPEG
    assert focal_35mm(tmp_path) == 28.0


@pytest.mark.parametrize("as_text", [False, True])
def test_a_phone_video_reports_its_35mm_focal_length(tmp_path, as_text):
    movie = tmp_path / "phone.mov"
    movie.write_bytes(_phone_movie(26.0, as_text))
    assert focal_35mm(movie) == pytest.approx(26.0)


def test_files_that_say_nothing_give_none(tmp_path):
    plain = tmp_path / "plain"
    plain.mkdir()
    cv2.imwrite(str(plain / "a.jpg"), np.zeros((8, 8, 3), np.uint8))
    assert focal_35mm(plain) is None
    (tmp_path / "junk.mp4").write_bytes(b"\x00\x00\x00\x01junk" + b"\xff" * 40)
    assert focal_35mm(tmp_path / "junk.mp4") is None
    assert focal_35mm(tmp_path / "missing.mp4") is None


def test_the_field_of_view_follows_the_full_frame_and_the_users_word_comes_first():
    # A lens as long as the full frame's diagonal sees it across the diagonal at 2·atan(1/2).
    diagonal = math.hypot(36, 24)
    assert horizontal_fov(diagonal, (36, 24)) == pytest.approx(
        math.degrees(2 * math.atan(0.5 * 36 / diagonal)))
    assert horizontal_fov(26.0, (1920, 1080)) == pytest.approx(71.9, abs=0.1)
    doc = {"focal_35mm": 26.0, "size": [1920, 1080]}
    fov, source = field_of_view(doc, FollowParams())
    assert (fov, source) == (pytest.approx(71.9, abs=0.1), "recorded")
    assert field_of_view(doc, FollowParams(field_of_view=50.0)) == (50.0, "given")
    # No lens recorded and no footage to read the room from: an unknown camera's.
    assert field_of_view({"focal_35mm": None, "size": [640, 480]}, FollowParams(),
                         (0, 10)) == (60.0, "default")
