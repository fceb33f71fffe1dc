"""Labelled clips (:class:`FootageClip`), and reading them from a CSV file in this project's
layout or another one (``--columns``).

Every problem is named with the file and the row: a missing column, a frame
that is not a number, a malformed column format, a file that is not UTF-8.
"""

import csv
import pathlib
import string
from dataclasses import dataclass

from ..errors import InputError

__all__ = ["CSV_FIELDS", "FootageClip", "read_clip_csv", "read_csv", "frame_number"]


@dataclass(frozen=True)
class FootageClip:
    """One labelled clip to teach the database.

    Attributes
    ----------
    videos : tuple of str
        One video per camera (synchronised takes of one performance).
    motion : str
        Motion id the clip shows.
    start, end : int or None
        0-based labelled frame range, ``end`` inclusive (None: the whole clip).
    views : tuple of (float, float)
        (azimuth, elevation) in degrees of each video's camera.
    action : str
        3D action capture keys for this motion ("": the library action ``EM_<motion>``).
    """

    videos: tuple
    motion: str
    start: int | None = None
    end: int | None = None
    views: tuple = ()
    action: str = ""


def _csv_path(path):
    path = pathlib.Path(path)
    if path.is_dir():
        raise InputError(f"{path}: is a folder, not a CSV file")
    if not path.is_file():
        raise InputError(f"{path}: no such CSV file")
    return path


def read_csv(path):
    """(column names, [(row number, row dict)]) of a CSV file with a header row (UTF-8,
    a byte-order mark allowed); a folder, a missing file, other text or a malformed CSV
    is named."""
    path = _csv_path(path)
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            return set(reader.fieldnames or ()), list(enumerate(reader, start=2))
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text (byte {exc.start} is 0x{exc.object[exc.start]:02x})"
                         f"; save the CSV as UTF-8") from None
    except csv.Error as exc:
        raise InputError(f"{path}: not a readable CSV file ({exc})") from None


def frame_number(value, row, name, base=0):
    """``value`` (a CSV cell) as a 0-based frame, None when empty; row ``row`` is named."""
    value = (value or "").strip()
    if not value:
        return None
    try:
        return int(value) - base
    except ValueError:
        raise InputError(f"row {row}: {name} must be a frame number, got {value!r}") from None


CSV_FIELDS = ("video", "motion", "start", "end", "azimuth", "elevation", "action")


def read_clip_csv(path, frame_base=0, columns=None, motions=None):
    """Labelled clips from a CSV file.

    Columns (header row required): ``video, motion, start, end`` and optionally
    ``azimuth, elevation, action``. ``video`` is relative to the CSV's folder
    unless absolute; ``start``/``end`` may be empty (the whole clip) and count
    from ``frame_base`` (1 for 1-based labels such as Le2i's).

    Parameters
    ----------
    columns : dict of str, optional
        Another layout: each field as a format string of the file's columns,
        e.g. Le2i's ``labels.csv`` is read with ``{"video": "{room}/Videos/{video}",
        "motion": "{label}", "start": "{fall_start_frame}", "end": "{fall_end_frame}"}``.
    motions : collection of str, optional
        Keep only rows of these motions (e.g. ``{"fall"}``).
    """
    path = _csv_path(path)
    layout = {f: "{" + f + "}" for f in CSV_FIELDS}
    unknown = sorted(set(columns or {}) - set(CSV_FIELDS))
    if unknown:
        raise InputError(f"unknown CSV field(s) {', '.join(unknown)}; fields are "
                         f"{', '.join(CSV_FIELDS)}")
    layout.update(columns or {})
    for name, fmt in layout.items():
        _placeholders(fmt, name)
    header, rows = read_csv(path)
    needed = {name for f in ("video", "motion", "start", "end")
              for name in _placeholders(layout[f])}
    missing = needed - header
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(sorted(missing))}")
    field = _CsvRow(layout, header)
    clips = [clip for row_no, row in rows
             if (clip := _csv_clip(row, row_no, field, path.parent, frame_base,
                                   motions)) is not None]
    if not clips:
        raise InputError(f"{path}: no rows" + (f" of motion(s) {', '.join(sorted(motions))}"
                                                if motions is not None else ""))
    return clips


@dataclass(frozen=True)
class _CsvRow:
    """Reads the fields of a CSV row through a layout of format strings."""

    layout: dict
    header: set

    def __call__(self, row, name):
        keys = _placeholders(self.layout[name])
        if any(k not in self.header for k in keys):
            return ""  # an optional field the file does not have
        return self.layout[name].format(**{k: row[k] or "" for k in keys}).strip()


def _csv_clip(row, row_no, field, folder, frame_base, motions):
    """The FootageClip of one CSV row, or None when its motion is not wanted."""
    motion = field(row, "motion")
    if motions is not None and motion not in motions:
        return None
    if not field(row, "video"):
        raise InputError(f"row {row_no}: no video named")
    video = pathlib.Path(field(row, "video"))
    video = video if video.is_absolute() else folder / video
    view = ()
    if field(row, "azimuth"):
        try:
            view = ((float(field(row, "azimuth")), float(field(row, "elevation") or 0.0)),)
        except ValueError:
            raise InputError(f"row {row_no}: azimuth/elevation must be degrees") from None
    return FootageClip((str(video),), motion,
                       frame_number(field(row, "start"), row_no, "start", frame_base),
                       frame_number(field(row, "end"), row_no, "end", frame_base), view,
                       field(row, "action"))


def _placeholders(fmt, field=None):
    """Column names a field's format string reads; a malformed one (``{room``, ``{}``,
    ``{0}``, ``{a.b}``) is refused, naming the ``field``."""
    try:
        names = [name for _, name, _, _ in string.Formatter().parse(fmt) if name is not None]
    except ValueError as exc:
        raise InputError(f"--columns: the format of {field!r}, {fmt!r}, is malformed ({exc})"
                         ) from None
    bad = [n for n in names if not n or n.isdigit() or not n.replace(" ", "_").replace(
        "-", "_").isidentifier()]
    if bad:
        raise InputError(f"--columns: the format of {field!r}, {fmt!r}, must name columns in "
                         f"braces, like {{video}}; got {{{bad[0]}}}")
    return names
