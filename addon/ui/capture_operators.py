"""Capture operators: film footage into segments and key them; re-key after overrides."""

import pathlib

import bpy

from ...core.errors import InputError
from ...core.footage.video import read_plate
from ...core.params import FollowParams
from ..services import capture_keying
from . import preferences, segment_list
from .bone_map_operators import settings_map
from .operator_base import JobOperator, ReportingOperator


def footage_path(settings):
    """The footage to read: a Movie Clip's file (its folder for an image sequence) or the path."""
    clip = settings.footage_clip
    if clip is not None:
        path = pathlib.Path(bpy.path.abspath(clip.filepath))
        return str(path.parent if clip.source == "SEQUENCE" else path)
    if not settings.footage_path:
        raise InputError("Choose the footage (a video file, an image folder or a Movie Clip)")
    return bpy.path.abspath(settings.footage_path)


def follow_params(s):
    """The capture settings' :class:`~...core.params.FollowParams`."""
    return FollowParams(s.person_height, s.field_of_view if s.use_field_of_view else None,
                        camera_height=s.camera_height,
                        camera_pitch=s.camera_pitch if s.use_camera_pitch else None)


def _inputs(context):
    settings = context.scene.eigenmotion
    s = settings.capture
    video = footage_path(s)
    database = preferences.database_path(settings)
    if not settings.database_path and not pathlib.Path(database).is_file():
        raise InputError(f"Choose the motion database first (no default database at {database}; "
                         f"Build Database writes one there)")
    if s.target is None:
        raise InputError("Choose the character armature to key")
    plate = read_plate(bpy.path.abspath(s.plate_path), shown=s.plate_path) \
        if s.plate_path else None
    end = None if s.end < 0 else s.end
    return {"video": video,
            "database": database, "armature": s.target.name,
            "start": s.start, "end": end, "plate": plate, "nla": s.use_nla,
            "mapping": settings_map(settings.bone_map), "previews": True,
            "follow": follow_params(s)}


class EIGENMOTION_OT_capture_footage(JobOperator, bpy.types.Operator):
    """Find the database's motions in the footage and key them onto the character"""

    bl_idname = "eigenmotion.capture_footage"
    bl_label = "Capture Footage"
    cancelled_message = "cancelled; nothing was keyed"

    def steps(self, context):
        return capture_keying.iter_capture_onto(**_inputs(context))

    def set_status(self, context, text):
        context.scene.eigenmotion.capture.status = text

    def finish(self, context, result):
        doc, segments, report = result
        s = context.scene.eigenmotion.capture
        segment_list.store_segments(s, segments, doc)
        segment_list.store_previews(segments, doc["database"])
        s.status = (f"{len(segments)} segments, {len(report['keyed'])} keyed onto "
                    f"{s.target.name} (bone map {report['bone_map']}); "
                    + capture_keying.camera_summary(report))
        return f"Captured: {s.status}"


class EIGENMOTION_OT_rekey_segments(ReportingOperator, bpy.types.Operator):
    """Key the listed segments again, with the motions chosen in the list"""

    bl_idname = "eigenmotion.rekey_segments"
    bl_label = "Re-key Segments"

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "eigenmotion", None)
        return s is not None and len(s.capture.segments) > 0

    def run(self, context):
        s = context.scene.eigenmotion.capture
        if s.target is None:
            raise InputError("Choose the character armature to key")
        segments = segment_list.segments_from_settings(s)
        report = capture_keying.key_segments(
            s.target, segments, segment_list.footage_doc(s), s.start, nla=s.use_nla,
            mapping=settings_map(context.scene.eigenmotion.bone_map), follow=follow_params(s))
        s.status = (f"re-keyed {len(report['keyed'])} segments onto {s.target.name}; "
                    + capture_keying.camera_summary(report))
        return s.status


CLASSES = (EIGENMOTION_OT_capture_footage, EIGENMOTION_OT_rekey_segments)
