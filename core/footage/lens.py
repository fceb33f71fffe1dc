"""The footage's own lens, where the file says: its 35 mm-equivalent focal length.

Phones write it: a JPEG's EXIF ``FocalLengthIn35mmFilm`` (tag 0xA405), and
an iPhone video's QuickTime metadata key
``com.apple.quicktime.camera.focal_length.35mm_equivalent``. A 35 mm
equivalent is defined on the diagonal (a 36 × 24 mm frame, 43.27 mm across),
so the horizontal field of view of a picture of any shape follows from it.
Nothing is guessed: a file that says nothing gives None, and keying uses the
default field of view of an unknown camera.
"""

import math
import pathlib
import struct

from .video import sequence_files

__all__ = ["focal_35mm", "horizontal_fov"]

FULL_FRAME_DIAGONAL = math.hypot(36.0, 24.0)
QUICKTIME_KEY = b"com.apple.quicktime.camera.focal_length.35mm_equivalent"
_EXIF_FOCAL_35 = 0xA405
_EXIF_IFD = 0x8769
MAX_MOVIE_BOX = 16 * 2 ** 20   # bytes of a video's metadata box read, at most
MAX_KEYS = 4096


def horizontal_fov(focal_35, size):
    """Horizontal field of view (degrees) of a ``size`` (w, h) picture with that 35 mm
    equivalent focal length (the diagonal's field of view is the full frame's)."""
    w, h = size
    half_diagonal = FULL_FRAME_DIAGONAL / (2.0 * float(focal_35))
    return math.degrees(2.0 * math.atan(half_diagonal * w / math.hypot(w, h)))


def focal_35mm(path):
    """The 35 mm-equivalent focal length (mm) a video or image folder records, or None."""
    path = pathlib.Path(path)
    try:
        if path.is_dir():
            first = sequence_files(path)[0]
            return _jpeg_focal(first.read_bytes()) if first.suffix.lower() in (".jpg", ".jpeg") \
                else None
        return _quicktime_focal(_movie_box(path))
    except (OSError, ValueError, struct.error, IndexError):
        return None   # unreadable metadata says nothing: the default lens is used


def _movie_box(path):
    """The ``moov`` box of an MP4/QuickTime file (bytes, b"" if none): the top-level boxes
    are walked by their sizes, so the media data before or after it is never read."""
    with open(path, "rb") as fh:
        while True:
            head = fh.read(8)
            if len(head) < 8:
                return b""
            size, kind = struct.unpack(">I4s", head)
            header = 8
            if size == 1:
                size, header = struct.unpack(">Q", fh.read(8))[0], 16
            if kind == b"moov":
                return fh.read(min(size - header, MAX_MOVIE_BOX)) if size else fh.read(MAX_MOVIE_BOX)
            if size < header:
                return b""
            fh.seek(size - header, 1)


def _jpeg_focal(data):
    """FocalLengthIn35mmFilm of a JPEG's EXIF, or None."""
    i = 2
    while i + 4 <= len(data) and data[i] == 0xFF:
        marker, length = data[i + 1], struct.unpack(">H", data[i + 2:i + 4])[0]
        if marker == 0xE1 and data[i + 4:i + 10] == b"Exif\0\0":
            return _tiff_focal(data[i + 10:i + 2 + length])
        if marker == 0xDA:   # image data: no metadata after it
            return None
        i += 2 + length
    return None


def _tiff_focal(tiff):
    order = {b"II": "<", b"MM": ">"}[tiff[:2]]

    def entries(offset):
        count = struct.unpack(order + "H", tiff[offset:offset + 2])[0]
        for k in range(count):
            tag, kind, n, value = struct.unpack(order + "HHI4s", tiff[offset + 2 + 12 * k:
                                                                     offset + 14 + 12 * k])
            yield tag, kind, value

    ifd0 = struct.unpack(order + "I", tiff[4:8])[0]
    for tag, _, value in entries(ifd0):
        if tag == _EXIF_IFD:
            for inner, kind, v in entries(struct.unpack(order + "I", value)[0]):
                if inner == _EXIF_FOCAL_35 and kind == 3:   # SHORT
                    focal = struct.unpack(order + "H", v[:2])[0]
                    return float(focal) if focal > 0 else None
    return None


def _quicktime_focal(data):
    """The focal length a QuickTime ``keys``/``ilst`` pair records under :data:`QUICKTIME_KEY`."""
    keys_at = data.find(b"keys")
    if keys_at < 4:
        return None
    count = struct.unpack(">I", data[keys_at + 8:keys_at + 12])[0]
    if count > MAX_KEYS:
        return None
    index, at = None, keys_at + 12
    for k in range(1, count + 1):
        size = struct.unpack(">I", data[at:at + 4])[0]
        if data[at + 8:at + size] == QUICKTIME_KEY:
            index = k
        at += size
    if index is None:
        return None
    ilst = data.find(b"ilst", at)
    at, end = ilst + 4, ilst - 4 + struct.unpack(">I", data[ilst - 4:ilst])[0]
    while 0 < ilst and at + 8 <= end:
        size, item = struct.unpack(">II", data[at:at + 8])
        if item == index:
            kind = struct.unpack(">I", data[at + 16:at + 20])[0] & 0xFFFFFF
            payload = data[at + 24:at + size]
            if kind == 23:   # big-endian 32-bit float
                value = struct.unpack(">f", payload[:4])[0]
            elif kind == 1:  # UTF-8 text
                value = float(payload.decode("utf-8"))
            else:
                return None
            return value if value > 0 else None
        at += max(size, 8)
    return None
