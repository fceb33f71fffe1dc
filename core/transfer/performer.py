"""A capture result → the performance to key, following the person in the footage.

The one function both the panel and ``eigenmotion capture --armature`` key
through (via :mod:`...addon.services.capture_keying`): the camera is fitted
from the person track (:mod:`.footage_camera`), the person's floor path
measured through it (:mod:`.observed`), and the segments baked along that
path at the footage's own frame rate (:mod:`.timeline`).
"""

import functools
import pathlib
from dataclasses import dataclass

import numpy as np

from ..avatar.motion_library import loops
from ..errors import InputError
from ..footage.lens import horizontal_fov
from ..footage.room_lens import room_lens, room_plate
from ..footage.track import PersonTrack
from ..params import FollowParams
from . import observed
from .footage_camera import FootageCamera, fit_footage_camera
from .timeline import Performance, bake_performance, library_clip

__all__ = ["FollowedPerformance", "follow_performer", "upright_frames", "check_follow_params",
           "field_of_view"]

MIN_UPRIGHT = 5   # frames of upright figure the camera's scale is read from, at least
UPRIGHT_ASPECT = 2.0   # a standing person's outline is at least this much taller than wide


@dataclass(frozen=True)
class FollowedPerformance:
    """What keying needs: the performance, the footage camera, and why there is none.

    Attributes
    ----------
    performance : Performance
    camera : FootageCamera or None
        None when the capture has no person track, or nobody stood on the floor.
    note : str
        Why there is no camera (shown to the user), else "".
    lens : str
        Where the camera's field of view came from (:func:`field_of_view`), "" without one.
    """

    performance: Performance
    camera: FootageCamera | None
    note: str = ""
    lens: str = ""


def check_follow_params(params):
    """``params`` if every setting is a usable number, else :class:`InputError` naming it
    (checked before any work, so a capture is not run for nothing)."""
    def bad(value, lo, hi):
        return not (isinstance(value, (int, float)) and lo <= value <= hi)
    if bad(params.person_height, 0.3, 3.0):
        raise InputError(f"the person's height must be 0.3-3 m, got {params.person_height!r}")
    for fov in (params.field_of_view, params.unknown_field_of_view):
        if fov is not None and bad(fov, 1.0, 170.0):
            raise InputError(f"the field of view must be within 1-170 degrees, got {fov!r}")
    if bad(params.camera_height, 0.0, 1000.0):
        raise InputError(f"the camera's height must be 0 (from the person's height) or up to "
                         f"1000 m, got {params.camera_height!r}")
    if params.camera_pitch is not None and bad(params.camera_pitch, -89.0, 89.0):
        raise InputError(f"the camera's tilt must be within ±89 degrees, got "
                         f"{params.camera_pitch!r}")
    return params


def field_of_view(doc, params, frames=None):
    """(horizontal field of view in degrees, where it came from) to fit the camera with.

    The user's (``"given"``), else the one the footage's own lens gives (its
    recorded 35 mm-equivalent focal length: ``"recorded"``), else the one the
    room's straight edges pin (:func:`~..footage.room_lens.room_lens`, on the
    median of frames spread over ``frames`` = (first, last), when the footage
    can be read: ``"room"``), else an unknown camera's (``"default"``).
    """
    if params.field_of_view is not None:
        return float(params.field_of_view), "given"
    if doc.get("focal_35mm") and doc.get("size"):
        return horizontal_fov(doc["focal_35mm"], doc["size"]), "recorded"
    room = _room_field(doc, frames)
    if room is not None:
        return room, "room"
    return float(params.unknown_field_of_view), "default"


def _room_field(doc, frames):
    """The field of view the room's edges pin, or None (footage not there, or not pinned)."""
    video, size = doc.get("video"), doc.get("size")
    if not video or not size or frames is None or not pathlib.Path(video).exists():
        return None
    stat = pathlib.Path(video).stat()
    return _room_field_of(str(video), stat.st_mtime_ns, stat.st_size, tuple(size), *frames)


@functools.lru_cache(maxsize=8)
def _room_field_of(video, mtime_ns, n_bytes, size, first, last):
    """:func:`_room_field` of one version of a file (its modification time and size are
    in the key): keying a capture again, onto another rig or with other settings, reads
    the same room, and its 15 seeks and the fit (about 1-2 s) are not repeated."""
    plate = room_plate(video, first, last)
    if plate is None or tuple(plate.shape[1::-1]) != size:
        return None
    lens = room_lens(plate)
    return None if lens is None else lens.hfov_deg


def _track_rows(segment, track):
    """The slice of ``track``'s rows that ``segment``'s frames cover."""
    return slice(max(0, segment.start_frame - track.first),
                 max(0, segment.end_frame - track.first + 1))


def segment_groups(segments, track):
    """int (n,): the segment each track row is in (-1 for none), in order."""
    groups = np.full(track.n_frames, -1)
    for k, s in enumerate(segments):
        groups[_track_rows(s, track)] = k
    return groups


def upright_frames(segments, track):
    """bool (n,): frames (rows of ``track``) where the person stands or walks upright.

    Those of cyclic segments (walking, running), where the figure is upright by
    what the motion is; without any, the frames where the figure is at least
    0.8 of its usual full height (the 90th percentile), which leaves out a fall,
    a crouch or a bend. Either way only a figure at least :data:`UPRIGHT_ASPECT`
    times as tall as it is wide (a standing or walking person; not one lying,
    crouching or with the legs hidden behind furniture, whatever recognition
    called the segment), and never one the picture cuts off: a short figure
    seen near the horizon would otherwise pass for a standing one far away.
    """
    up = np.zeros(track.n_frames, bool)
    for s in segments:
        if loops(s.motion):
            up[_track_rows(s, track)] = True
    with np.errstate(invalid="ignore"):
        slender = (track.contact[:, 1] - track.top) >= UPRIGHT_ASPECT * track.width
    up &= track.whole & slender
    if up.sum() >= MIN_UPRIGHT:
        return up
    if not (track.whole & slender).any():
        return up
    height = np.where(track.whole & slender, track.contact[:, 1] - track.top, np.nan)
    return track.whole & slender & (height >= 0.8 * np.nanpercentile(height, 90))


def _prior_elevation(segments):
    """The matched views' elevation over the frames of segments that have one (0 without)."""
    views = [(s.end_frame - s.start_frame + 1, s.view[1]) for s in segments if s.view is not None]
    if not views:
        return 0.0
    weights, values = np.array(views, dtype=np.float64).T
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cumulative, cumulative[-1] / 2.0)])


def _rows(values, track, first_frame, n):
    """Track rows for frames first_frame .. first_frame + n - 1 (NaN beyond the track)."""
    out = np.full((n,) + values.shape[1:], np.nan)
    lo = first_frame - track.first
    src = np.arange(n) + lo
    ok = (src >= 0) & (src < track.n_frames)
    out[ok] = values[src[ok]]
    return out


def follow_performer(doc, segments, clip_for=library_clip, first_frame=0, params=None):
    """Fit the footage's camera and bake the performance along the person's path.

    Parameters
    ----------
    doc : dict
        The capture document (:func:`~..footage.capture.segments_to_json`): ``fps``,
        ``frame_count``, and for following the person ``size`` and ``track``.
    segments : sequence of Segment
    clip_for : callable(Segment) -> MotionClip or None
    first_frame : int
        Footage frame of the performance's first frame (the capture's start).
    params : FollowParams, optional
        The defaults when None.

    Returns
    -------
    FollowedPerformance
    """
    params = check_follow_params(params or FollowParams())
    fps, n = float(doc["fps"]), int(doc["frame_count"]) - int(first_frame)
    if n < 1:
        raise InputError(f"nothing to key: the capture ends at frame {doc['frame_count'] - 1}, "
                         f"before its start {first_frame}")
    camera, path, spread, centre, note = None, None, None, None, "the capture has no person track"
    lens = ""
    if doc.get("track") and doc.get("size"):
        track = PersonTrack.from_json(doc["track"])
        spread = _rows(track.spread, track, first_frame, n)
        hfov, lens = field_of_view(doc, params, (track.first, track.first + track.n_frames - 1))
        try:
            camera = fit_footage_camera(
                track, doc["size"], upright_frames(segments, track), _prior_elevation(segments),
                person_height=params.person_height, hfov_deg=hfov,
                camera_height=params.camera_height or None, pitch_deg=params.camera_pitch,
                groups=segment_groups(segments, track))
        except InputError as exc:
            note = str(exc)    # reported with the result; the performance is keyed in place
        else:
            note = ""
            path = observed.filled(_rows(observed.floor_path(camera, track, fps), track,
                                         first_frame, n))
            centre = _rows(observed.centre_height(camera, track), track, first_frame, n)
            if not np.isfinite(path).all():
                camera, path, centre = None, None, None
                note = "the person is never seen on the floor"
    if centre is None:   # footage that cannot say where the body went down (not a script)
        centre = np.full(n, np.nan)
    performance = bake_performance(segments, n, fps, first_frame, clip_for, path, spread,
                                   centre=centre)
    return FollowedPerformance(performance, camera, note, lens if camera is not None else "")
