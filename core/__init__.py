"""Eigenmotion's numeric core: pure numpy/OpenCV, never imports Blender.

The patent's method (JP 2008-165580) in five pieces:

* :class:`MotionTemplate` — a silhouette clip → one motion template vector;
* :class:`Eigenspace` — the Karhunen–Loève transform of the templates;
* :class:`Quantiser` and :class:`BTreeIndex` — eigen-coordinates → B-tree keys,
  with exact and approximate nearest-neighbour search;
* :class:`MotionDatabase` — everything above in one SQLite file;
* :class:`Matcher` — template → nearest motion, or "unknown".
"""

from .database import Entry, MotionDatabase, build_database
from .eigenspace import Eigenspace
from .errors import (
    CancelledError,
    DatabaseError,
    EigenmotionError,
    InputError,
    NotFittedError,
    StillMotionError,
)
from .index import BTreeIndex, brute_force_search
from .matcher import Match, Matcher, calibrate_threshold, view_threshold, view_thresholds
from .quantiser import Quantiser
from .template import MotionTemplate, WindowedTemplates

__all__ = [
    "BTreeIndex",
    "CancelledError",
    "DatabaseError",
    "Eigenspace",
    "EigenmotionError",
    "Entry",
    "InputError",
    "Match",
    "Matcher",
    "MotionDatabase",
    "MotionTemplate",
    "NotFittedError",
    "Quantiser",
    "StillMotionError",
    "WindowedTemplates",
    "brute_force_search",
    "build_database",
    "calibrate_threshold",
    "view_threshold",
    "view_thresholds",
]
