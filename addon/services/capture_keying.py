"""Capture a video and key the recognised motion onto an armature (one service).

Shared by ``./eigenmotion capture … --armature NAME`` and
``blender -b FILE --command eigenmotion capture …``. Everything that can fail
(reading the footage, the database, mapping the rig) happens before the scene
is touched; the result replaces the armature's previous capture action.
"""

import bpy

from ...core.errors import InputError
from ...core.footage.service import iter_capture_video
from ...core.jobs import drive
from ...core.method.database import MotionDatabase
from ...core.transfer.avatar_to_character import TARGET_MAPS, detect_target_map
from ...core.transfer.timeline import bake_segments, library_clip, warp_clip
from . import keying
from .action_clips import clip_resolver


def key_segments(arm, segments, fps, n_frames, first_frame=0, mapping_name=None, nla=False,
                 blend_frames=4, mapping=None, clip_for=library_clip):
    """Bake segments into one avatar motion, time-warp it to the scene and key it on ``arm``.

    With ``nla`` each keyed segment becomes its own action on an NLA strip
    (one track per segment, later ones above, each blending in over
    ``blend_frames`` and holding its last pose); otherwise one baked action.

    ``mapping`` (avatar → character bone) overrides the detected preset;
    ``clip_for`` chooses each segment's 3D motion (see
    :func:`.action_clips.clip_resolver`).

    Returns the keying report (see :func:`capture_onto`).
    """
    if mapping is not None:
        mapping_name = "custom"
    else:
        mapping_name = mapping_name or detect_target_map(b.name for b in arm.data.bones)
        mapping = TARGET_MAPS[mapping_name]
    deltas, root, keyed = bake_segments(segments, n_frames, first_frame=first_frame,
                                        clip_for=clip_for)
    if not keyed:
        raise InputError("no segment matched a motion with a 3D action to key (all still, "
                         "unknown, or matched entries whose action is not in this file)")
    scene = bpy.context.scene
    scene_fps = scene.render.fps / scene.render.fps_base
    n_scene = max(1, int(round(deltas.shape[0] * scene_fps / fps)))
    if n_scene != deltas.shape[0]:
        deltas, root = warp_clip(deltas, root, n_scene)
    facing = None
    if scene.camera is not None:
        # Seen from the scene camera as the matched ring camera saw the avatar.
        views = [(s.end_frame - s.start_frame, s.view) for s in segments
                 if s.view is not None and s.motion in {k[0] for k in keyed}]
        if views:
            facing = keying.facing_for_camera(arm, scene.camera, max(views)[1][0])
    if nla:
        _to_nla(arm, deltas, root, keyed, mapping, facing, scene.frame_start, scene_fps / fps,
                first_frame, blend_frames)
        name = f"{len(keyed)} NLA strips"
    else:
        name = keying.key_motion_on(arm, deltas, root, mapping, frame_start=scene.frame_start,
                                    facing=facing)[0].name
    scene.frame_end = scene.frame_start + n_scene - 1
    return {"action": name, "bone_map": mapping_name, "facing": facing,
            "frames": (scene.frame_start, scene.frame_end), "keyed": keyed}


def _to_nla(arm, deltas, root, keyed, mapping, facing, frame_start, ratio, first_frame, blend):
    """One NLA strip per keyed segment, replacing any earlier capture result."""
    ad = arm.animation_data_create()
    for track in [t for t in ad.nla_tracks if t.name.startswith(keying.CAPTURE_ACTION)]:
        ad.nla_tracks.remove(track)
    for old in [a for a in bpy.data.actions if a.name.startswith(keying.CAPTURE_ACTION + "_")]:
        bpy.data.actions.remove(old)
    for i, (motion, a, b) in enumerate(keyed):
        s0 = int(round((a - first_frame) * ratio))
        s1 = max(s0, int(round((b - first_frame + 1) * ratio)) - 1)
        name = f"{keying.CAPTURE_ACTION}_{i:02d}_{motion}"
        action, _ = keying.key_motion_on(arm, deltas[s0:s1 + 1], root[s0:s1 + 1], mapping,
                                         action_name=name, frame_start=frame_start + s0,
                                         facing=facing)
        ad.action = None
        track = ad.nla_tracks.new()
        track.name = name
        strip = track.strips.new(name, frame_start + s0, action)
        strip.extrapolation = "HOLD_FORWARD" if i else "HOLD"
        strip.blend_in = min(blend, (s1 - s0) // 2) if i else 0
    baked = bpy.data.actions.get(keying.CAPTURE_ACTION)
    if baked is not None:
        bpy.data.actions.remove(baked)


def iter_capture_onto(video, database, armature, start=0, end=None, plate=None, threshold=None,
                      nla=False, mapping=None, previews=False):
    """Step by step (yields :class:`~...core.jobs.Progress`); returns (doc, segments, report).

    Closing the generator early cancels before anything is keyed.
    """
    arm = bpy.data.objects.get(armature)
    if arm is None or arm.type != "ARMATURE":
        raise InputError(f"{armature!r} is not an armature object in this file")
    mapping_name = None
    if mapping is None:  # fail before the work
        mapping_name = detect_target_map(b.name for b in arm.data.bones)
    else:
        missing = sorted(set(mapping.values()) - {b.name for b in arm.data.bones})
        if missing:
            raise InputError(f"the bone map names bones {', '.join(missing)} that armature "
                             f"{armature!r} does not have")
    db = database if isinstance(database, MotionDatabase) else MotionDatabase.load(database)
    try:
        doc, segments = yield from iter_capture_video(video, db, start=start, end=end,
                                                      plate=plate, threshold=threshold,
                                                      previews=previews)
        report = key_segments(arm, segments, doc["fps"], doc["frame_count"] - start, start,
                              mapping_name, nla=nla, mapping=mapping,
                              clip_for=clip_resolver(db.entries))
    finally:
        if db is not database:
            db.close()
    return doc, segments, report


def capture_onto(video, database, armature, start=0, end=None, plate=None, threshold=None,
                 progress=None, nla=False, mapping=None):
    """Capture ``video`` and key the recognised motion onto the armature named ``armature``.

    Returns
    -------
    (dict, list of Segment, dict)
        The capture JSON document, the segments, and a keying report:
        ``action``, ``bone_map``, ``frames`` (scene frame range) and
        ``keyed`` (the segments keyed with a library clip).
    """
    return drive(iter_capture_onto(video, database, armature, start, end, plate, threshold, nla,
                                   mapping), progress)
