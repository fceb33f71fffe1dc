"""BVH motion capture → avatar motions, through Blender's own BVH importer.

A spec names a file or a folder of ``.bvh`` files, optionally with a motion
id and a frame range: ``[MOTION=]PATH[:START-END]`` (frames as the file
numbers them, from 1, end inclusive). Each file is imported, its joint
positions read back, the import removed again, and the motion retargeted onto
the avatar (:mod:`..core.transfer.bvh_to_avatar`). Long takes can be cut into windows.
"""

import pathlib
import re
from dataclasses import dataclass

import bpy
import numpy as np

from ...core.errors import InputError
from ...core.transfer.bvh_check import check_bvh_file
from ...core.transfer.bvh_to_avatar import BONE_MAPS, detect_bone_map, required_joints, retarget_positions

_SPEC = re.compile(r"^(?:(?P<motion>[A-Za-z0-9_\-]+)=)?(?P<path>.+?)(?::(?P<a>\d+)-(?P<b>\d+))?$")


@dataclass(frozen=True)
class BvhClip:
    """One retargeted clip (a whole take, a frame range or one window of it)."""

    motion: str
    name: str
    deltas: np.ndarray
    root: np.ndarray
    fps: float
    source: str


def parse_spec(spec):
    """(motion id or None, list of files, (start, end) or None) of a BVH spec."""
    m = _SPEC.match(spec.strip())
    if not m:
        raise InputError(f"cannot read BVH spec {spec!r}: expected [MOTION=]PATH[:START-END]")
    path = pathlib.Path(bpy.path.abspath(m["path"]))
    if path.is_dir():
        files = sorted(path.glob("*.bvh"))
        if not files:
            raise InputError(f"folder {str(path)!r} holds no .bvh files")
    elif path.is_file():
        files = [path]
    else:
        raise InputError(f"BVH file {str(path)!r} does not exist")
    span = None
    if m["a"] is not None:
        span = (int(m["a"]), int(m["b"]))
        if span[1] <= span[0]:
            raise InputError(f"BVH spec {spec!r}: frame range {span[0]}-{span[1]} is empty")
    return m["motion"], files, span


def _import(path):
    """Blender's importer on a checked file; what a failure left behind is removed."""
    before, actions_before = set(bpy.data.objects), set(bpy.data.actions)
    try:
        bpy.ops.import_anim.bvh(filepath=str(path), global_scale=1.0, use_fps_scale=False,
                                update_scene_fps=False, update_scene_duration=False)
    except (RuntimeError, ValueError, IndexError, KeyError) as exc:
        # Blender's message embeds the importer's traceback: its last line says what.
        lines = [ln.strip() for ln in str(exc).splitlines()
                 if ln.strip() and not ln.strip().startswith("Location:")]
        for obj in set(bpy.data.objects) - before:
            bpy.data.objects.remove(obj)
        for action in set(bpy.data.actions) - actions_before:
            bpy.data.actions.remove(action)
        raise InputError(f"{path}: not a readable BVH file "
                         f"({lines[-1] if lines else type(exc).__name__})") from None


def read_joint_positions(path, span=None):
    """Import a BVH, read the joints a bone map needs over ``span``, remove the import.

    Returns
    -------
    (bone map name, dict of joint → (T, 3) positions, fps)
    """
    path = pathlib.Path(path)
    fps = check_bvh_file(path).fps   # a damaged file is named here, not in Blender's parser
    before, actions_before = set(bpy.data.objects), set(bpy.data.actions)
    _import(path)
    new = [o for o in bpy.data.objects if o not in before]
    scene = bpy.context.scene
    frame = scene.frame_current
    try:
        arms = [o for o in new if o.type == "ARMATURE"]
        if not arms or arms[0].animation_data is None or arms[0].animation_data.action is None:
            raise InputError(f"{path}: the BVH importer produced no animated skeleton")
        arm = arms[0]
        try:
            key = detect_bone_map(b.name for b in arm.data.bones)
        except InputError as exc:
            raise InputError(f"{path}: {exc}") from exc
        first, last = (int(round(f)) for f in arm.animation_data.action.frame_range)
        a, b = span or (first, last)
        if a < first or b > last:
            raise InputError(f"{path}: frame range {a}-{b} is outside the take ({first}-{last})")
        names = required_joints(BONE_MAPS[key])
        bones = [arm.pose.bones[n] for n in names]
        world = np.array(arm.matrix_world)
        pos = np.empty((b - a + 1, len(names), 3))
        for i, f in enumerate(range(a, b + 1)):
            scene.frame_set(f)
            pos[i] = [tuple(pb.head) for pb in bones]
        pos = pos @ world[:3, :3].T + world[:3, 3]
        return key, {n: pos[:, j] for j, n in enumerate(names)}, fps
    finally:
        for obj in new:
            data = obj.data
            bpy.data.objects.remove(obj)
            if data is not None and data.users == 0 and isinstance(data, bpy.types.Armature):
                bpy.data.armatures.remove(data)
        for action in set(bpy.data.actions) - actions_before:
            bpy.data.actions.remove(action)
        scene.frame_set(frame)


def load_clips(specs, window=0, stride=0):
    """Retargeted clips of every spec; windows of ``window`` frames (at 30 fps) if > 0."""
    clips = []
    for spec in specs:
        motion, files, span = parse_spec(spec)
        for path in files:
            key, joints, fps = read_joint_positions(path, span)
            deltas, root = retarget_positions(joints, BONE_MAPS[key], fps)
            label = motion or path.stem
            source = f"{path.name}:{span[0]}-{span[1]}" if span else path.name
            n = deltas.shape[0]
            if window and window < n:
                step = stride or window
                for s in range(0, n - window + 1, step):
                    d, r = deltas[s:s + window], root[s:s + window] - [root[s, 0], root[s, 1], 0.0]
                    clips.append(BvhClip(label, f"{label}[{s}-{s + window - 1}]", d, r, 30.0,
                                         f"{source} window {s}-{s + window - 1}"))
            else:
                clips.append(BvhClip(label, label, deltas, root, 30.0, source))
    return clips
