"""A BVH file checked whole before Blender's importer reads it.

Blender's importer fails on a truncated or damaged file with an IndexError
deep in its parser and prints its traceback; so every file is read here first,
line by line (memory stays flat on long takes): the hierarchy's channel count,
the ``Frames:`` and ``Frame Time:`` header, and every frame line holding one
number per channel. Whatever is wrong is named with its line.
"""

import math
import pathlib

from ..errors import InputError

__all__ = ["BvhHeader", "check_bvh_file"]


class BvhHeader:
    """What a checked BVH file holds: ``channels``, ``frames`` and ``frame_time`` (s)."""

    def __init__(self, channels, frames, frame_time):
        self.channels, self.frames, self.frame_time = channels, frames, frame_time

    @property
    def fps(self):
        return 1.0 / self.frame_time


def _header_value(line, name, kind, path, line_no):
    try:
        value = kind(line.split(":", 1)[1])
    except (IndexError, ValueError):
        raise InputError(f"{path}: line {line_no}: {name!r} is not followed by a number") from None
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{path}: line {line_no}: {name} must be positive, got {value}")
    return value


def _channel_count(words, path, line_no):
    try:
        return int(words[1])
    except (IndexError, ValueError):
        raise InputError(f"{path}: line {line_no}: CHANNELS without a count") from None


def _read_header(lines, path):
    """(channels, frames, frame time) from the lines up to and including 'Frame Time'."""
    channels, frames, seen_hierarchy = 0, None, False
    for line_no, line in lines:
        words = line.split()
        if not words:
            continue
        head = words[0].upper()
        if not seen_hierarchy:
            if head != "HIERARCHY":
                raise InputError(f"{path}: not a BVH file (it does not start with HIERARCHY)")
            seen_hierarchy = True
        elif head == "CHANNELS":
            channels += _channel_count(words, path, line_no)
        elif head == "FRAMES:":
            frames = _header_value(line, "Frames", int, path, line_no)
        elif line.strip().lower().startswith("frame time"):
            if frames is None:
                raise InputError(f"{path}: line {line_no}: 'Frame Time' before 'Frames'")
            return channels, frames, _header_value(line, "Frame Time", float, path, line_no)
    if not seen_hierarchy:
        raise InputError(f"{path}: empty file, not a BVH file")
    raise InputError(f"{path}: not a BVH file (no 'Frame Time' line): truncated?")


def check_bvh_file(path):
    """Check ``path`` as a BVH file; returns its :class:`BvhHeader`.

    Raises
    ------
    InputError
        Not a BVH file, no channels, a bad header, a frame line of the wrong length or
        not numbers (a file cut mid-line), or no frame lines at all.
    """
    path = pathlib.Path(path)
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            lines = enumerate(fh, start=1)
            channels, frames, frame_time = _read_header(lines, path)
            if channels < 1:
                raise InputError(f"{path}: the hierarchy declares no CHANNELS")
            count = 0
            for line_no, line in lines:
                values = line.split()
                if not values:
                    continue
                if len(values) != channels:
                    raise InputError(f"{path}: line {line_no}: frame {count + 1} holds "
                                     f"{len(values)} values, the hierarchy has {channels} "
                                     f"channels (truncated or damaged)")
                try:
                    [float(v) for v in values]
                except ValueError:
                    raise InputError(f"{path}: line {line_no}: frame {count + 1} holds a value "
                                     f"that is not a number") from None
                count += 1
    except OSError as exc:
        raise InputError(f"{path}: cannot read this BVH file ({exc.strerror or exc})") from None
    if count == 0:
        raise InputError(f"{path}: the header says {frames} frames but the file holds none "
                         f"(truncated)")
    # Fewer whole frame lines than the header says is common in real files (LAFAN1's
    # fallAndGetUp1_subject1 says 5047 and holds 5046); Blender reads the lines there are.
    return BvhHeader(channels, min(frames, count), frame_time)
