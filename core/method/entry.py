"""What one database point is a template of."""

import unicodedata
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["ORIGINS", "ENTRY_COLUMNS", "Entry", "check_entry_text"]

ORIGINS = ("avatar", "footage")
ENTRY_COLUMNS = ("motion", "action", "frame_start", "frame_end", "fps",
                  "azimuth_deg", "elevation_deg", "origin", "source", "take")


@dataclass(frozen=True)
class Entry:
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

    def __post_init__(self):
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
