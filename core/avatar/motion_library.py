"""The bundled library of basic motions, authored as code.

Each motion is a function of time giving joint angles (:mod:`.posing`):
keyed poses with monotone cubic easing, or closed-form cycles for walk and
run. :func:`build_clip` turns one into bone rotations and a root path that
stands on the floor; the Blender layer keys them as FK actions.

Root motion: ``walk`` and ``run`` travel towards −y (the avatar's front) with
the stance foot fixed on the floor; every other motion keeps planted feet
where they are, so the hips move only as the legs dictate (a fall forward or
backward carries them on once the feet leave the floor).

Variants: a clip may vary another motion (``variant_of``) — a fall forward, a
slow walk. It is filmed into its own entries and keyed as itself, but capture
answers the motion it varies (:attr:`MotionSpec.motion`): what the person did
is "fall", how they did it is the clip.
"""

import functools
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from . import rig
from .keyed_poses import KEYS, STAND, pose
from .posing import compose, flat_foot_ankle, interpolate_keys, solve_root

__all__ = ["FPS", "ACTION_PREFIX", "MOTION_IDS", "MOTIONS", "MotionSpec", "MotionClip", "build_clip",
           "motion_spec", "clip_id_of", "active_span", "active_part"]

FPS = 30.0
ACTION_PREFIX = "EM_"  # the library's 3D actions are EM_<motion id>


@dataclass(frozen=True)
class MotionSpec:
    """Metadata of one library motion (what the database build reads)."""

    id: str
    label: str
    description: str
    duration: float
    loops: bool = False
    root_motion: bool = False
    ground: str = "feet"
    plant_until: float = float("inf")
    variant_of: str = ""   # a variant's motion: capture answers it (a fall forward is a fall)
    steps: int = 0         # steps in one play of a cyclic clip (0: not a gait)

    @property
    def motion(self):
        """The motion id capture reports for this clip: its own, or the one it varies."""
        return self.variant_of or self.id


@dataclass(frozen=True)
class MotionClip:
    """A motion sampled at :data:`FPS`.

    Attributes
    ----------
    spec : MotionSpec
    deltas : ndarray of float64, shape (T, n_bones, 3, 3)
        World-delta rotation of every bone of :mod:`.rig`.
    root : ndarray of float64, shape (T, 3)
        Translation of the Hips from the rest pose.
    fps : float
    """

    spec: MotionSpec
    deltas: np.ndarray = field(repr=False)
    root: np.ndarray = field(repr=False)
    fps: float = FPS

    @property
    def n_frames(self):
        return int(self.deltas.shape[0])


# ---------------------------------------------------------------- cycles
def _gait(t, period, hip_amp, knee_stance, clearance, lean, arm_amp, elbow, twist):
    """Closed-form gait cycle (sagittal plane), a leg in stance half the cycle.

    Stance: the knee stays at ``knee_stance`` and the thigh turns at a
    constant rate from ``hip_amp`` in front of an offset to ``hip_amp`` behind
    it, so the planted foot carries the body forward at an even speed. The
    offset makes the front and the rear leg reach equally far down, so the
    feet swap with both on the floor. Swing: the ankle travels from its
    toe-off spot to the next footfall, easing in and out (still on the
    floor at both ends), lifted ``clearance`` at mid-swing; hip and knee
    follow by two-bone IK. At each swap the legs are where the other phase
    has them, so nothing pops, and the foot lands without sliding."""
    d = interpolate_keys(t, [(0.0, pose(elbow=elbow, pitch=lean))])
    thigh, shin = rig.bone_length("UpperLeg.L"), rig.bone_length("LowerLeg.L")
    k = np.radians(knee_stance)

    def ankle(a):  # ankle relative to the hip (forward, up) for thigh angle a, knee k
        return thigh * np.sin(a) + shin * np.sin(a - k), -(thigh * np.cos(a) + shin * np.cos(a - k))

    amp = np.radians(hip_amp)
    lo, hi = -amp, amp  # offset with equal reach in front and behind (monotone: bisection)
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if ankle(mid + amp)[1] < ankle(mid - amp)[1] else (lo, mid)
    front, rear = (lo + hi) / 2 + amp, (lo + hi) / 2 - amp
    stride = ankle(front)[0] - ankle(rear)[0]  # ankle to ankle at the swap
    reach = thigh + shin - 1e-3  # the farthest a swing ankle is placed from the hip

    cycle = {"l": (t / period + 0.25) % 1.0}
    cycle["r"] = (cycle["l"] + 0.5) % 1.0
    swing = {s: cycle[s] < 0.5 for s in "lr"}
    stance_angle = {s: front + (rear - front) * np.clip(2 * cycle[s] - 1, 0, 1) for s in "lr"}
    for s, other in (("l", "r"), ("r", "l")):
        p = np.clip(2 * cycle[s], 0, 1)  # swing progress
        sx, sz = ankle(stance_angle[other])  # the planted ankle, relative to the hip
        qx = sx - stride + stride * (1 - np.cos(np.pi * p))  # from behind it to in front of it
        # Lifted by the bump, and where the stride would outreach the leg (the foot ahead
        # of the hip before it lands), by as much as keeps it within reach.
        need = -sz - np.sqrt(np.clip(reach * reach - qx * qx, 0, None))
        qz = sz + np.maximum(clearance * np.sin(np.pi * p) ** 1.5, need)
        r2 = np.clip(qx * qx + qz * qz, (thigh - shin) ** 2, (thigh + shin) ** 2)
        bend = np.arccos(np.clip((r2 - thigh ** 2 - shin ** 2) / (2 * thigh * shin), -1, 1))
        a_swing = np.arctan2(qx, -qz) + np.arctan2(shin * np.sin(bend), thigh + shin * np.cos(bend))
        a = np.where(swing[s], a_swing, stance_angle[s])
        d[f"hip_flex_{s}"] = np.degrees(a) + d["pitch"]
        d[f"knee_{s}"] = np.where(swing[s], np.degrees(bend), knee_stance)
        d[f"ankle_{s}"] = flat_foot_ankle(d, s) + np.where(
            swing[s], 10.0 * np.sin(np.pi * p) ** 2, 0.0)
    phi = 2 * np.pi * t / period
    d["arm_fwd_l"] = -arm_amp * np.sin(phi)
    d["arm_fwd_r"] = arm_amp * np.sin(phi)
    d["spine_twist"] = twist * np.sin(phi)
    # The step into frame t keeps still the foot planted at t - 1: at a swap the landing
    # foot is still a few millimetres short of its spot, the lifting one is on it.
    plant = np.where(swing["l"], "r", "l")
    return d, np.concatenate([plant[:1], plant[:-1]])


def _walk(t):
    return _gait(t, 1.2, 22.0, 6.0, 0.09, 2.0, 18.0, 15.0, 6.0)


def _walk_slow(t):
    # An unhurried walk (0.8 steps/s, shorter strides, arms hanging): how people walk
    # about a room, where the brisk cycle above is crossing a street.
    return _gait(t, 1.6, 15.0, 4.0, 0.06, 3.0, 9.0, 12.0, 4.0)


def _run(t):
    return _gait(t, 0.7, 32.0, 18.0, 0.22, 12.0, 35.0, 85.0, 10.0)


_M = MotionSpec
SPECS = {s.id: s for s in (
    _M("lift_heavy", "Lift heavy load",
       "Squat, grip a box-sized load and strain up to standing holding it at the waist.", 3.2),
    _M("pick_up", "Pick something up",
       "Bend and kneel, reach the floor with the right hand, stand with the object.", 2.6),
    _M("sit_hold_stomach", "Sit holding stomach",
       "Clutch the belly, double over and sink to sitting on the floor.", 3.3, ground="body",
       plant_until=2.0),
    _M("cover_head", "Cover head", "Both hands over the head, ducking.", 2.0),
    _M("walk", "Walk", "One walking cycle (two steps), travelling forward (-y); loops.", 1.2,
       loops=True, root_motion=True, steps=2),
    _M("fall", "Fall", "Lose balance, knees buckle, collapse sideways and lie on the floor.", 2.8,
       ground="body", plant_until=0.5),
    _M("fall_forward", "Fall forward", "Trip, stagger a step, catch the floor with the hands and "
       "lie face down.", 2.8, ground="body", plant_until=0.25, variant_of="fall"),
    _M("fall_walking", "Fall while walking", "Trip mid-stride, pitch forward and land face "
       "down.", 2.8, ground="body", plant_until=0.0, variant_of="fall"),
    _M("fall_backward", "Fall backward", "Slip, sit down hard and fall onto the back.", 2.8,
       ground="body", plant_until=0.25, variant_of="fall"),
    _M("fall_from_chair", "Fall from a chair", "Slump sideways off a chair-height seat onto "
       "the floor (the seat is not modelled).", 2.8, ground="body", plant_until=0.45,
       variant_of="fall"),
    _M("walk_slow", "Walk slowly", "One unhurried walking cycle (two steps); loops.", 1.6,
       loops=True, root_motion=True, variant_of="walk", steps=2),
    _M("run", "Run", "Two running cycles (four strides), travelling forward (-y); loops.", 1.4,
       loops=True, root_motion=True, steps=4),
    _M("jump", "Jump", "Crouch, jump up with arms swinging overhead, land and recover.", 1.7),
    _M("wave_one_hand", "Wave one hand", "Raise the right hand and wave, then lower it.", 2.4),
    _M("wave_both_hands", "Wave both hands", "Both hands raised overhead, waving side to side.", 2.4),
    _M("sit_down", "Sit down", "Sit down onto a chair-height seat (the seat is not modelled).", 2.2),
    _M("stand_up", "Stand up", "Stand up from a chair-height seat.", 2.2),
    _M("bend", "Bend over", "Bend forward at the waist with straight legs and straighten up.", 2.5),
)}
MOTION_IDS = tuple(SPECS)   # every library clip, variants included
MOTIONS = tuple(dict.fromkeys(s.motion for s in SPECS.values()))   # what capture answers


def _wave(t, both):
    raise_w = np.clip(np.minimum(t / 0.5, (2.4 - t) / 0.5), 0, 1)
    raise_w = raise_w * raise_w * (3 - 2 * raise_w)
    fade = np.clip((t - 0.4) / 0.2, 0, 1) * np.clip((2.0 - t) / 0.2, 0, 1)
    osc = np.sin(2 * np.pi * 2.2 * (t - 0.5)) * fade
    d = interpolate_keys(t, [(0.0, STAND)])
    sides = ("l", "r") if both else ("r",)
    for s in sides:
        d[f"arm_down_{s}"] = 78 - (78 + (65 if both else 55)) * raise_w + 12 * osc * raise_w
        d[f"elbow_{s}"] = 12 + (25 if both else 45) * raise_w + 20 * osc * raise_w
        d[f"arm_fwd_{s}"] = 15 * raise_w
    if both:
        d["spine_side"] = 4 * osc * raise_w
    return d


def clip_id_of(action_name):
    """The library clip an action name keys (``EM_<id>``), or None for any other action."""
    if action_name.startswith(ACTION_PREFIX) and action_name[len(ACTION_PREFIX):] in SPECS:
        return action_name[len(ACTION_PREFIX):]
    return None


def loops(motion_id):
    """Whether a motion is cyclic: one the library loops (walk, run). Motions the
    library does not have (user actions, footage entries) are one-shot."""
    spec = SPECS.get(motion_id)
    return spec is not None and spec.loops


def motion_spec(motion_id):
    """Metadata of a library motion; :class:`InputError` for an unknown id."""
    if motion_id not in SPECS:
        raise InputError(f"unknown library motion {motion_id!r}; choose from {', '.join(MOTION_IDS)}")
    return SPECS[motion_id]


def build_clip(motion_id, fps=FPS):
    """Sample a library motion: bone rotations and a grounded root path.

    Returns
    -------
    MotionClip
        ``n_frames = round(duration * fps) + 1``; a looping clip's last frame
        repeats its first pose (root translation aside).
    """
    spec = motion_spec(motion_id)
    t = np.arange(int(round(spec.duration * fps)) + 1) / fps
    plant = None
    lift = None
    if motion_id == "walk":
        d, plant = _walk(t)
    elif motion_id == "walk_slow":
        d, plant = _walk_slow(t)
    elif motion_id == "run":
        d, plant = _run(t)
    elif motion_id in ("wave_one_hand", "wave_both_hands"):
        d = _wave(t, motion_id == "wave_both_hands")
        plant = np.full(t.size, "both")
    else:
        d = interpolate_keys(t, KEYS[motion_id])
        plant = np.full(t.size, "both")
        if motion_id not in ("jump",):
            # Feet stay level on the floor unless the motion lifts them.
            for s in "lr":
                d[f"ankle_{s}"] = d[f"ankle_{s}"] + flat_foot_ankle(d, s)
        else:
            # Feet flat on the floor except in the air (0.45-1.0 s), blended over 0.1 s
            # at take-off and landing so the ankles do not snap.
            air = np.clip((t - 0.4) / 0.1, 0, 1) * np.clip((1.05 - t) / 0.1, 0, 1)
            air = air * air * (3 - 2 * air)
            for s in "lr":
                d[f"ankle_{s}"] = d[f"ankle_{s}"] + (1.0 - air) * flat_foot_ankle(d, s)
            t0, t1 = 0.55, 0.98
            flight = np.clip((t - t0) * (t1 - t) / ((t1 - t0) / 2) ** 2, 0, None)
            lift = 9.81 * ((t1 - t0) / 2) ** 2 / 2 * flight
            plant = np.where((t > t0) & (t < t1), "", "both")
        plant = np.where(t < spec.plant_until, plant, "")
    deltas = compose(d)
    root = solve_root(deltas, d, ground=spec.ground, plant=plant, lift=lift)
    return MotionClip(spec, deltas, root, fps)


@functools.cache
def active_span(motion_id):
    """(start, end) in seconds of the part of a library clip that moves, or None.

    The span holding the central 90 % of the clip's joint rotation change: a
    fall moves in its first 1.2 of 2.8 seconds and then lies still. Capture
    keeps a one-shot motion's segment to this long at its natural speed, the
    rest holding the final pose (``still``), and keying plays this part over
    the segment. None for motions the library does not have (user actions,
    footage entries), whose whole clip is the motion.
    """
    if motion_id not in SPECS:
        return None
    clip = build_clip(motion_id)
    change = np.linalg.norm(np.diff(clip.deltas, axis=0).reshape(clip.n_frames - 1, -1), axis=1)
    cumulative = np.cumsum(change) / max(float(change.sum()), 1e-12)
    first = int(np.searchsorted(cumulative, 0.05))
    last = int(np.searchsorted(cumulative, 0.95)) + 1   # change j leads to frame j + 1
    return first / clip.fps, min(last, clip.n_frames - 1) / clip.fps


def active_part(clip):
    """A one-shot library clip cut to its :func:`active_span`; any other clip unchanged."""
    span = None if clip.spec.loops else active_span(clip.spec.id)
    if span is None:
        return clip
    a, b = (int(round(t * clip.fps)) for t in span)
    return MotionClip(clip.spec, clip.deltas[a:b + 1], clip.root[a:b + 1], clip.fps)
