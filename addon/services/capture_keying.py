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
from ...core.params import FollowParams
from ...core.transfer.avatar_to_character import TARGET_MAPS, detect_target_map
from ...core.transfer.performer import check_follow_params, follow_performer
from ...core.transfer.timeline import library_clip
from . import footage_scene, keying
from .action_clips import clip_resolver

SCENE_FIRST = 1   # scene frame of footage frame 0 (Blender's first frame)


def key_segments(arm, segments, doc, first_frame=0, mapping_name=None, nla=False, blend_frames=4,
                 mapping=None, clip_for=library_clip, follow=None):
    """Key the performance of ``segments`` on ``arm``, following the person in the footage.

    ``doc`` is the capture document (fps, frame_count, and for following the
    person its size and track: :func:`...core.transfer.performer.follow_performer`).
    Footage frame N is keyed on scene frame ``SCENE_FIRST + N`` at the footage's
    frame rate; with a fitted camera the footage is put behind a matching scene
    camera (:func:`.footage_scene.show_footage`) that stands where it sees the
    character's first position as the footage saw the person.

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
    keying.check_uniform_scale(arm)
    followed = follow_performer(doc, segments, clip_for, first_frame, follow)
    perf = followed.performance
    scene = bpy.context.scene
    footage_scene.set_frame_rate(scene, doc["fps"])
    frame_start = SCENE_FIRST + first_frame
    target = keying.target_skeleton(arm, mapping)
    skeleton = target[0]
    floor, facing, root = None, None, perf.root.copy()
    if followed.camera is not None:
        floor = perf.root[:, :2] - perf.root[0, :2]
        facing = perf.facing
        hips_xy = skeleton.heads[skeleton.names.index(mapping["Hips"]), :2]
        # The camera stands on the floor the soles are put on.
        location = (*(hips_xy - perf.root[0, :2]), skeleton.floor_height + followed.camera.height)
        footage_scene.show_footage(scene, doc["video"], doc["size"], SCENE_FIRST,
                                   followed.camera, location)
    else:
        root[:, :2] -= root[0, :2]
    if nla:
        _to_nla(arm, perf, root, floor, facing, mapping, frame_start, first_frame, blend_frames,
                target)
        name = f"{len(perf.keyed)} NLA strips"
    else:
        name = keying.key_motion_on(arm, perf.deltas, root, mapping, frame_start=frame_start,
                                    facing=facing, floor=floor, target=target)[0].name
    scene.frame_start, scene.frame_end = frame_start, frame_start + perf.deltas.shape[0] - 1
    camera = followed.camera
    return {"action": name, "bone_map": mapping_name, "keyed": perf.keyed,
            "frames": (scene.frame_start, scene.frame_end),
            "camera": None if camera is None else {
                "height_m": round(camera.height, 3), "pitch_deg": round(camera.pitch_deg, 2),
                "lens_mm": round(camera.lens_mm, 2), "lens_from": followed.lens},
            "note": followed.note}


def camera_summary(report):
    """One line on the footage camera of a keying report (what the user is told)."""
    cam = report["camera"]
    if cam is None:
        return f"keyed in place, no footage camera: {report['note']}"
    return (f"footage camera {cam['height_m']:.2f} m high, tilted {cam['pitch_deg']:.1f}°, "
            f"{cam['lens_mm']:.1f} mm ({LENS_FROM.get(cam.get('lens_from'), 'lens')})")


LENS_FROM = {"given": "lens given", "recorded": "lens the file records",
             "room": "lens from the room's edges", "default": "default lens: unknown camera"}


def _to_nla(arm, perf, root, floor, facing, mapping, frame_start, first_frame, blend, target):
    """One NLA strip per keyed segment, replacing any earlier capture result."""
    ad = arm.animation_data_create()
    for track in [t for t in ad.nla_tracks if t.name.startswith(keying.CAPTURE_ACTION)]:
        ad.nla_tracks.remove(track)
    for old in [a for a in bpy.data.actions if a.name.startswith(keying.CAPTURE_ACTION + "_")]:
        bpy.data.actions.remove(old)
    for i, (motion, a, b) in enumerate(perf.keyed):
        s0, s1 = a - first_frame, b - first_frame
        part = slice(s0, s1 + 1)
        name = f"{keying.CAPTURE_ACTION}_{i:02d}_{motion}"
        action, _ = keying.key_motion_on(
            arm, perf.deltas[part], root[part], mapping, action_name=name,
            frame_start=frame_start + s0, facing=None if facing is None else facing[part],
            floor=None if floor is None else floor[part], target=target)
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
                      nla=False, mapping=None, previews=False, follow=None, search="exact"):
    """Step by step (yields :class:`~...core.jobs.Progress`); returns (doc, segments, report).

    Closing the generator early cancels before anything is keyed.
    """
    arm = keying.armature_named(armature)
    mapping_name = None
    keying.check_uniform_scale(arm)   # fail before the work
    follow = check_follow_params(follow or FollowParams())
    if mapping is None:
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
                                                      previews=previews, search=search)
        report = key_segments(arm, segments, doc, start, mapping_name, nla=nla,
                              mapping=mapping, clip_for=clip_resolver(db.entries), follow=follow)
    finally:
        if db is not database:
            db.close()
    return doc, segments, report


def capture_onto(video, database, armature, start=0, end=None, plate=None, threshold=None,
                 progress=None, nla=False, mapping=None, follow=None, search="exact"):
    """Capture ``video`` and key the recognised motion onto the armature named ``armature``.

    Returns
    -------
    (dict, list of Segment, dict)
        The capture JSON document, the segments, and a keying report:
        ``action``, ``bone_map``, ``frames`` (scene frame range), ``keyed``
        (the segments keyed with a clip), ``camera`` (the fitted footage
        camera's height, pitch and lens, or None) and ``note`` (why there is
        no camera, else "").
    """
    return drive(iter_capture_onto(video, database, armature, start, end, plate, threshold, nla,
                                   mapping, follow=follow, search=search), progress)
