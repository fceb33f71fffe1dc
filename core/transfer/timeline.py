"""Segments → one continuous avatar performance over the footage's frames.

Footage frame N is performance frame N − ``first_frame``: nothing is
resampled, so the scene runs at the footage's rate. Each segment's clip is
placed by the kind of motion it is (issue 16):

* **cyclic** (the library loops it: walk, run): looped, never stretched,
  at the cadence seen in the footage (:func:`.observed.step_rate`; else the
  speed seen over the clip's own stride, so the feet keep pace; else the
  clip's own rate), travelling along the person's floor path, facing the way
  they go;
* **one-shot** (fall, sit down, pick up, …): its moving part
  (:func:`~..avatar.motion_library.active_part`) at its natural speed, sped
  up or slowed down at most to :data:`ONE_SHOT_RATES` to fit the segment,
  started where the figure's height in the footage changes as the clip's does
  (:mod:`.lineup`; else where the segment starts) and holding its final pose
  to the end; placed where the person was at the start, facing as the matched
  view says;
* **still**: the pose reached so far, held (a fall stays lying); so is a
  gait segment over which the person does not travel (lying after a fall,
  answered ``run``: a gait carries a person across the floor);
* **unknown** or a motion with no 3D clip: a blend from the pose before to
  the pose after (or either held, at the ends); the bind pose is never keyed.

Where two segments meet, the jump in every bone's rotation, the root and the
facing fades out over :data:`BLEND_SECONDS` (inertialisation,
:mod:`.transitions`), so no pose pops.
"""

from dataclasses import dataclass

import numpy as np

from ..avatar.motion_library import MOTION_IDS, active_part, build_clip
from ..errors import InputError
from ..rotations import continuous_sign, matrix_to_quaternion, quaternion_to_matrix, yaw_rotation
from . import observed
from .lineup import ALIGN_SECONDS, lined_up_start
from .transitions import fill_holds, inertialise

__all__ = ["Performance", "sample_clip", "library_clip", "bake_performance", "REST_FACING"]

REST_FACING = -np.pi / 2   # the avatar's front at rest (-y), as a world angle from +x
ONE_SHOT_RATES = (0.8, 1.25)   # a one-shot clip plays at no less and no more than this speed
CYCLE_RATES = (0.5, 2.0)       # a cycle's cadence against the clip's own
MIN_TRAVEL_SPEED = 0.2         # m/s: slower than this, the path says nothing about facing
BLEND_SECONDS = 0.3
HALF_TURN_SECONDS = 0.6        # a change of facing turns no faster than half a turn in this


@dataclass(frozen=True)
class Performance:
    """An avatar performance over footage frames.

    Attributes
    ----------
    deltas : ndarray of float64, shape (n, n_bones, 3, 3)
        World-delta rotation of every avatar bone, in the avatar's own axes.
    root : ndarray of float64, shape (n, 3)
        Hips position: x, y on the floor (world metres, the footage's floor when a
        path was given), z the clip's height of the hips over its rest height.
    facing : ndarray of float64, shape (n,)
        World angle of the avatar's front (radians from +x; :data:`REST_FACING`
        is its rest facing).
    keyed : list of (str, int, int)
        (motion, first, last footage frame) of the segments keyed with a clip.
    timing : list of dict
        Per keyed segment: ``motion``, ``rate`` (the clip's speed against its own),
        ``steps_per_second`` (a gait's cadence, else None) and ``cadence`` (where
        the rate came from: "footage" steps, the "stride" at the footage's
        speed, the "clip" itself, or "natural" for a one-shot motion); ``first``
        and ``last``, the segment's footage frames, and ``start``, the footage
        frame its clip starts on (a one-shot lined up with the footage, :mod:`.lineup`).
    """

    deltas: np.ndarray
    root: np.ndarray
    facing: np.ndarray
    keyed: list
    timing: list


def sample_clip(clip, positions):
    """Poses of ``clip`` at fractional frame ``positions`` (m,): sign-aligned, renormalised
    quaternion interpolation of the rotations, linear for the root. Returns
    (deltas (m, n_bones, 3, 3), root (m, 3))."""
    pos = np.clip(np.asarray(positions, dtype=np.float64), 0.0, clip.n_frames - 1)
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, clip.n_frames - 1)
    f = (pos - lo)[:, None]
    q = continuous_sign(matrix_to_quaternion(clip.deltas))
    qi = q[lo] * (1 - f[:, :, None]) + q[hi] * f[:, :, None]
    qi /= np.linalg.norm(qi, axis=-1, keepdims=True)
    return quaternion_to_matrix(qi), clip.root[lo] * (1 - f) + clip.root[hi] * f


def library_clip(segment):
    """The library clip of an accepted segment's motion, or None (the default resolver)."""
    if segment.accepted and segment.motion in MOTION_IDS:
        return build_clip(segment.motion)
    return None


def bake_performance(segments, n_frames, fps, first_frame=0, clip_for=library_clip, path=None,
                     spread=None, camera_xy=(0.0, 0.0), centre=None):
    """The avatar performance for footage frames ``first_frame .. first_frame + n_frames - 1``.

    Parameters
    ----------
    segments : sequence of Segment
        From :class:`~..footage.capture.CaptureAnalyzer`, in order.
    n_frames : int
    fps : float
        The footage's frame rate (the performance's).
    clip_for : callable(Segment) -> MotionClip or None
    path : ndarray, shape (n_frames, 2), optional
        The person's floor position per frame (:func:`.observed.floor_path`);
        without it cyclic motions travel at the clip's speed from where the
        performance is.
    spread : ndarray, shape (n_frames,), optional
        The lower legs' spread per frame (:class:`~..footage.track.PersonTrack`), for cadence.
    camera_xy : (float, float)
        Where the camera stands on the floor: a matched view's azimuth is read from it.
    centre : ndarray, shape (n_frames,), optional
        How high the figure's centre is, as a share of where it is while the person
        stands (:func:`.observed.centre_height`): a one-shot clip starts where its own
        centre moves the same way (:func:`.lineup.lined_up_start`), or, where it is
        measured too seldom near the segment (NaN: not measured), with its onset on the
        segment's start; None for segments not from footage (a script), whose one-shot
        clips start at their segments' starts.

    Returns
    -------
    Performance
    """
    if n_frames < 1:
        raise InputError(f"cannot bake a performance of {n_frames} frames")
    fps = float(fps)
    state = _Bake(n_frames, fps, path, spread, np.asarray(camera_xy, dtype=np.float64), centre)
    pieces = []
    for seg in segments:
        a, b = max(seg.start_frame - first_frame, 0), min(seg.end_frame - first_frame, n_frames - 1)
        if b < a:
            continue
        pieces.append((seg, a, b, clip_for(seg), seg.motion == "still"))
    pieces = _gaits_in_place_held(pieces, state)
    keyed = []
    for i, (seg, a, b, clip, still) in enumerate(pieces):
        if clip is None:
            state.hold(a, b, still)
            continue
        if clip.spec.loops:
            state.cycle(clip, a, b, seg)
        else:
            state.one_shot(active_part(clip), a, b, seg, _spill(pieces, i))
        keyed.append((seg.motion, seg.start_frame, seg.end_frame))
    if not keyed:
        raise InputError("no segment matched a motion with a 3D action to key (all still, "
                         "unknown, or matched entries whose action is not in this file)")
    deltas, root, facing = fill_holds(state.deltas, state.root, state.facing, state.holds)
    blend = max(1, int(round(BLEND_SECONDS * fps)))
    deltas, root, facing = inertialise(deltas, root, facing, state.boundaries, blend,
                                       int(round(HALF_TURN_SECONDS * fps)))
    return Performance(deltas, root, facing, keyed, state.timing)


def _gaits_in_place_held(pieces, state):
    """Pieces with every gait over which the person does not travel turned into a held
    stretch: a gait carries a person across the floor, so one who stays put (lying after a
    fall, answered `run`) is not walking. Only where another piece has a pose to hold."""
    held = [(seg, a, b, None, True)
            if clip is not None and clip.spec.loops and clip.spec.steps and state.stays_put(a, b)
            else (seg, a, b, clip, still) for seg, a, b, clip, still in pieces]
    return held if any(piece[3] is not None for piece in held) else pieces


def _spill(pieces, i):
    """The last frame a one-shot clip of piece ``i`` may play on to: the end of the held
    stretch after it (a fall finishes before the lying is held)."""
    spill = pieces[i][2]
    for _, _, after, later, _ in pieces[i + 1:]:
        if later is not None:
            break
        spill = after
    return spill


class _Bake:
    """The performance being filled segment by segment (frames not yet keyed are NaN)."""

    def __init__(self, n, fps, path, spread, camera_xy, centre=None):
        from ..avatar import rig

        self.fps, self.camera_xy = fps, camera_xy
        self.centre = None if centre is None else np.asarray(centre, dtype=np.float64)
        self.path = None if path is None else np.asarray(path, dtype=np.float64)
        # The heading along the whole path, read once (each gait segment takes its share).
        self.travel = None if path is None else observed.heading(self.path, fps)
        self.spread = spread
        self.deltas = np.full((n, len(rig.BONES), 3, 3), np.nan)
        self.root = np.full((n, 3), np.nan)
        self.facing = np.full(n, np.nan)
        self.holds = []        # (first, last, still?) frames to fill from their neighbours
        self.boundaries = []   # frames where a new clip starts
        self.played = -1                # last frame a one-shot clip played on to
        self.timing = []
        self.where = np.zeros(2)        # floor position reached so far (no path)
        self.heading = REST_FACING      # facing reached so far

    def hold(self, a, b, still):
        a = max(a, self.played + 1)     # frames a one-shot clip played on into are kept
        if a <= b:
            self.holds.append((a, b, still))

    def cycle(self, clip, a, b, seg):
        """A looped clip over frames a..b at the observed cadence, on the observed path."""
        n = b - a + 1
        duration = (clip.n_frames - 1) / clip.fps
        travel = clip.root[-1, :2] - clip.root[0, :2]
        speed = self._speed(a, b)
        rate, source = None, "clip"
        if clip.spec.steps and self.spread is not None:
            seen = observed.step_rate(self.spread[a:b + 1], self.fps)
            rate, source = (None, source) if seen is None else \
                (seen / (clip.spec.steps / duration), "footage")
        if rate is None and speed is not None and np.linalg.norm(travel) > 0:
            rate, source = speed / (np.linalg.norm(travel) / duration), "stride"
        rate = float(np.clip(rate if rate is not None else 1.0, *CYCLE_RATES))
        self._timed(seg, rate, source,
                    rate * clip.spec.steps / duration if clip.spec.steps else None, 0)
        phase = (np.arange(n) * rate * clip.fps / self.fps) % (clip.n_frames - 1)
        deltas, root = sample_clip(clip, phase)
        # The sway about the clip's straight-line travel; the travel itself is the footage's.
        sway = root[:, :2] - clip.root[0, :2] - np.outer(phase / (clip.n_frames - 1), travel)
        facing = self._path_facing(a, b)
        if self.path is not None:
            floor = self.path[a:b + 1]
        else:
            step = rate * np.linalg.norm(travel) / duration / self.fps
            along = np.stack([np.cos(facing), np.sin(facing)], axis=1)
            floor = self.where + np.cumsum(along * step, axis=0) - along[0] * step
        self._put(a, b, deltas, _turned(sway, facing) + floor, root[:, 2], facing)

    def one_shot(self, clip, a, b, seg, spill):
        """A clip's moving part at (about) its natural speed, then its end pose; it starts
        where the figure's centre moves as the clip's does (near frame a; where the
        footage cannot say, with its onset on frame a) and may play
        on to frame ``spill`` (the end of the held stretch after it)."""
        natural = (clip.n_frames - 1) / clip.fps * self.fps + 1   # footage frames it takes
        rate = float(np.clip(natural / (b - a + 1), *ONE_SHOT_RATES)) if b > a else 1.0
        step = rate * clip.fps / self.fps                          # clip frames a frame
        reach = int(round(ALIGN_SECONDS * self.fps))
        start = lined_up_start(clip, step, self.centre, a, max(a - reach, self.played + 1),
                               min(a + reach, b), self.fps)
        first = min(a, start)
        n = min(max(b - start + 1, int(np.ceil((clip.n_frames - 1) / step)) + 1),
                spill - start + 1)
        last = start + n - 1
        self.played = last
        self._timed(seg, rate, "natural", None, start - a)
        # Frames before a later start hold the clip's first pose.
        deltas, root = sample_clip(clip, np.r_[np.zeros(start - first), np.arange(n) * step])
        where = self.path[first] if self.path is not None else self.where
        facing = np.full(last - first + 1, self._view_facing(seg, where))
        moved = _turned(root[:, :2] - root[0, :2], facing)
        self._clear(first, last)
        self._put(first, last, deltas, moved + where, root[:, 2], facing)

    def _clear(self, first, last):
        """Forget holds and boundaries an earlier piece left inside frames first..last (a
        one-shot moved earlier plays over them)."""
        self.holds = [(h0, min(h1, first - 1), still) for h0, h1, still in self.holds
                      if h0 < first]
        self.boundaries = [f for f in self.boundaries if not first <= f <= last]

    def _timed(self, seg, rate, source, steps_per_second, moved):
        self.timing.append({"motion": seg.motion, "first": seg.start_frame,
                            "start": int(seg.start_frame + moved),
                            "last": seg.end_frame, "rate": rate, "cadence": source,
                            "steps_per_second": steps_per_second})

    def _put(self, a, b, deltas, floor, height, facing):
        self.deltas[a:b + 1] = deltas
        self.root[a:b + 1, :2], self.root[a:b + 1, 2] = floor, height
        self.facing[a:b + 1] = facing
        self.where, self.heading = floor[-1].copy(), float(facing[-1])
        if a > 0:
            self.boundaries.append(a)

    def stays_put(self, a, b):
        """Whether the person's path moves less than :data:`MIN_TRAVEL_SPEED` over a..b."""
        speed = self._speed(a, b)
        return speed is not None and speed < MIN_TRAVEL_SPEED

    def _speed(self, a, b):
        """The person's mean floor speed over frames a..b (m/s), or None without a path."""
        if self.path is None or b <= a:
            return None
        steps = np.linalg.norm(np.diff(self.path[a:b + 1], axis=0), axis=1)
        return float(steps.sum() / ((b - a) / self.fps))

    def _path_facing(self, a, b):
        """Facing per frame along the path where the person travels, else held."""
        n = b - a + 1
        if self.path is None:
            return np.full(n, self.heading)
        angle, speed = (x[a:b + 1] for x in self.travel)
        moving = speed >= MIN_TRAVEL_SPEED
        if not moving.any():
            return np.full(n, self.heading)
        idx = np.arange(n)
        # Hold the last heading through slow stretches (forward, then the first one back).
        held = np.maximum.accumulate(np.where(moving, idx, -1))
        first = int(np.argmax(moving))
        return np.unwrap(angle[np.where(held >= 0, held, first)])

    def _view_facing(self, seg, where):
        """The front that puts the camera at the matched view's azimuth, else the one held."""
        if seg.view is None or self.path is None:
            return self.heading
        to_camera = self.camera_xy - where
        return float(np.arctan2(to_camera[1], to_camera[0]) - np.radians(seg.view[0]))


def _turned(xy, facing):
    """Avatar-axes floor vectors (n, 2) turned to world axes for a front of ``facing`` (n,)."""
    spin = yaw_rotation(np.asarray(facing) - REST_FACING)[:, :2, :2]
    return np.einsum("nij,nj->ni", spin, xy)
