"""What one database point is a template of."""

import re
import unicodedata
from typing import NamedTuple

import numpy as np

from ..errors import InputError

__all__ = ["ORIGINS", "ENTRY_COLUMNS", "Entry", "check_entry_text", "entries_of_rows",
           "entries_of_columns"]

ORIGINS = ("avatar", "footage")
ENTRY_COLUMNS = ("motion", "action", "frame_start", "frame_end", "fps",
                  "azimuth_deg", "elevation_deg", "origin", "source", "take")


class _EntryFields(NamedTuple):
    motion: str
    action: str = ""
    frame_start: int = 0
    frame_end: int = 0
    fps: float = 30.0
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    origin: str = "avatar"
    source: str = ""
    take: int = -1


class Entry(_EntryFields):
    """What one database point is a template of.

    Attributes
    ----------
    motion : str
        Motion id, e.g. ``"fall"``.
    action : str
        Source 3D action whose motion capture keys for this entry.
    frame_start, frame_end : int
        Frame range of the clip (end inclusive): in the action for avatar
        entries, in the video (0-based) for footage entries.
    fps : float
        Frame rate of the clip.
    azimuth_deg, elevation_deg : float
        Direction of the (virtual or real) camera that filmed it.
    origin : {"avatar", "footage"}
        Filmed by the virtual ring, or made from real footage (claim 3).
    source : str
        Footage entries: the video file.
    take : int
        Footage entries: one number per labelled clip added, shared by the
        windows cut from it (what the panel lists and removes); -1 otherwise.
    """

    # A tuple, not a dataclass: a million-entry database makes a million of these when it
    # is opened, and a tuple of checked values is made in a tenth of the time.
    __slots__ = ()

    def __new__(cls, *args, **kwargs):
        entry = super().__new__(cls, *args, **kwargs)
        entry._check()
        return entry

    def _check(self):
        for name in ("motion", "action", "source"):
            check_entry_text(name, getattr(self, name))
        if not self.motion.strip():
            raise InputError(f"entry motion must be a non-empty string, got {self.motion!r}")
        for name in ("frame_start", "frame_end", "take"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise InputError(f"entry {name} must be a whole number, got {value!r}")
        for name in ("fps", "azimuth_deg", "elevation_deg"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or not np.isfinite(value):
                raise InputError(f"entry {name} must be a finite number, got {value!r}")
        if not self.fps > 0:
            raise InputError(f"entry fps must be positive, got {self.fps}")
        if self.origin not in ORIGINS:
            raise InputError(f"entry origin must be one of {ORIGINS}, got {self.origin!r}")
        if self.frame_end < self.frame_start:
            raise InputError(f"entry frame range {self.frame_start}-{self.frame_end} is reversed")


def check_entry_text(name, value):
    """Text fields are printed (motion names in every segment line): no control
    characters, so a stored name can never forge a line of output."""
    if not isinstance(value, str):
        raise InputError(f"entry {name} must be text, got {value!r}")
    if any(unicodedata.category(c) in ("Cc", "Zl", "Zp") for c in value):
        raise InputError(f"entry {name} {value!r} holds control characters")


# Unicode categories Cc (C0, DEL and C1 controls), Zl and Zp: what check_entry_text refuses.
_CONTROL = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029]")
_TEXT, _WHOLE, _NUMBER = ("motion", "action", "source"), ("frame_start", "frame_end", "take"), \
    ("fps", "azimuth_deg", "elevation_deg")


def entries_of_rows(rows):
    """Entries of stored rows (tuples in :data:`ENTRY_COLUMNS` order), checked as
    :func:`entries_of_columns` checks them.

    Raises
    ------
    InputError
        ``"entry i: ..."`` for the first bad row.
    """
    if not rows:
        return []
    return entries_of_columns(dict(zip(ENTRY_COLUMNS, (list(c) for c in zip(*rows)))))


def entries_of_columns(columns):
    """Entries of stored columns ({name: values} for every name of :data:`ENTRY_COLUMNS`,
    all of one length; whole numbers and numbers may be int64 / float64 arrays), checked
    as :class:`Entry` checks one, a column at a time: a million-entry database's entries
    then take about a second, not twenty. When a column fails, the rows are checked one
    by one, so the first bad row is named as ``Entry(*row)`` would name it.

    Raises
    ------
    InputError
        ``"entry i: ..."`` for the first bad row.
    """
    values = [columns[name].tolist() if isinstance(columns[name], np.ndarray) else columns[name]
              for name in ENTRY_COLUMNS]
    if values[0] and not _columns_pass(columns):
        for i, row in enumerate(zip(*values)):
            try:
                Entry(*row)
            except InputError as exc:
                raise InputError(f"entry {i}: {exc}") from None
    make = tuple.__new__      # every value already checked: skip the per-entry checks
    return [make(Entry, row) for row in zip(*values)]


def _of_kind(values, kind, types):
    """Whether a column holds only values of ``types`` (an array: of numpy ``kind``)."""
    if isinstance(values, np.ndarray):
        return values.dtype.kind in kind
    return {type(v) for v in values} <= types


def _columns_pass(columns):
    for name in _TEXT:
        values = set(columns[name])
        if {type(v) for v in values} != {str} or any(_CONTROL.search(v) for v in values):
            return False
    if not all(m.strip() for m in set(columns["motion"])):
        return False
    if not all(_of_kind(columns[name], "i", {int}) for name in _WHOLE):
        return False
    for name in _NUMBER:
        if not _of_kind(columns[name], "if", {int, float}):
            return False
        if not np.isfinite(np.asarray(columns[name], dtype=np.float64)).all():
            return False
    return (np.min(np.asarray(columns["fps"], dtype=np.float64)) > 0
            and set(columns["origin"]) <= set(ORIGINS)
            and bool((np.asarray(columns["frame_end"]) >= np.asarray(columns["frame_start"])).all()))
