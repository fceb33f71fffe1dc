"""Eigenmotion's numeric core: pure numpy/OpenCV, never imports Blender.

The patent's method (JP 2008-165580) in five pieces:

* :class:`MotionTemplate` — a silhouette clip → one motion template vector;
* :class:`Eigenspace` — the Karhunen–Loève transform of the templates;
* :class:`Quantiser` and :class:`BTreeIndex` — eigen-coordinates → B-tree keys,
  with exact and approximate nearest-neighbour search;
* :class:`MotionDatabase` — everything above in one SQLite file;
* :class:`Matcher` — template → nearest motion, or "unknown".

and the capture built on it: :class:`CaptureAnalyzer` (silhouettes →
segments), :func:`capture_video` (a video → the capture JSON) and
:func:`add_footage` (labelled footage → database entries, claim 3).

Subpackages, one concern each: :mod:`.method` (the five pieces above),
:mod:`.footage` (silhouettes, windows, capture, footage entries),
:mod:`.avatar` (rig, body, posing, motion library), :mod:`.transfer` (BVH →
avatar, avatar → your character, timeline), :mod:`.render` (cameras,
rasteriser), :mod:`.generated` (synthetic footage); beside them the error
family (:mod:`.errors`), input checks, rotations and the long-job protocol
(:mod:`.jobs`).
"""

from .errors import (
    CancelledError,
    DatabaseError,
    EigenmotionError,
    InputError,
    NotFittedError,
    StillMotionError,
)
from .footage.capture import CaptureAnalyzer
from .footage.entries import add_footage
from .footage.service import capture_video
from .footage.windows import WindowPlan
from .method.database import Entry, MotionDatabase, build_database
from .method.eigenspace import Eigenspace
from .method.index import BTreeIndex, brute_force_search
from .method.matcher import Match, Matcher, calibrate_threshold, view_threshold, view_thresholds
from .method.quantiser import Quantiser
from .method.template import MotionTemplate

__all__ = [
    "BTreeIndex",
    "CaptureAnalyzer",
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
    "WindowPlan",
    "add_footage",
    "brute_force_search",
    "build_database",
    "calibrate_threshold",
    "capture_video",
    "view_threshold",
    "view_thresholds",
]
