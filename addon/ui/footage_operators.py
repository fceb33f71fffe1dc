"""Database › Add Footage: teach the database motions from real footage, list and remove takes."""

import bpy
from bpy.props import IntProperty

from ...core.errors import InputError
from ...core.footage.entries import FootageClip, iter_add_footage, list_takes, read_clip_csv, remove_takes
from ...core.method.database import MotionDatabase
from . import preferences
from .operator_base import JobOperator, ReportingOperator


def clips_from_settings(teach):
    """The clips the panel describes (``scene.eigenmotion.teach``): its CSV clip list, or its
    one labelled clip."""
    if teach.csv:
        return read_clip_csv(bpy.path.abspath(teach.csv), frame_base=teach.frame_base)
    if not teach.footage:
        raise InputError("Choose the footage to teach (a video file or image folder), or a "
                         "clip list")
    if not teach.motion.strip():
        raise InputError("Name the motion the footage shows")
    end = None if teach.end < 0 else teach.end
    return [FootageClip((bpy.path.abspath(teach.footage),), teach.motion.strip(), teach.start,
                        end, ((teach.azimuth, teach.elevation),), teach.action.strip())]


def store_takes(teach, database):
    """Mirror the database's footage takes into the panel's list."""
    teach.takes.clear()
    for t in list_takes(database):
        item = teach.takes.add()
        item.take, item.motion, item.entries = t["take"], t["motion"], t["entries"]
        item.frame_start, item.frame_end = t["frames"]
        item.sources = ", ".join(bpy.path.basename(p) for p in t["sources"])


class EIGENMOTION_OT_add_footage_entries(JobOperator, bpy.types.Operator):
    """Cut labelled footage into capture windows and add them to the database as entries of
    the motion (the eigenspace is refit; the file is replaced only when all is done)"""

    bl_idname = "eigenmotion.add_footage_entries"
    bl_label = "Add Footage Entries"
    bl_options = {"REGISTER"}  # changes a file on disk, not the scene
    cancelled_message = "cancelled; the database is unchanged"

    def steps(self, context):
        s = context.scene.eigenmotion
        return iter_add_footage(preferences.database_path(s), clips_from_settings(s.teach))

    def set_status(self, context, text):
        context.scene.eigenmotion.teach.status = text

    def finish(self, context, database):
        t = context.scene.eigenmotion.teach
        store_takes(t, database)
        footage = sum(take.entries for take in t.takes)
        t.status = f"{len(database)} entries ({footage} from footage in {len(t.takes)} takes)"
        return f"Database updated: {t.status}"


class _TakesOperator(ReportingOperator):
    """Read or change the database's takes, then show them: ``work(settings)`` returns
    (database, status)."""

    bl_options = {"REGISTER"}  # changes a file on disk, not the scene

    def set_status(self, context, text):
        context.scene.eigenmotion.teach.status = text

    def run(self, context):
        s = context.scene.eigenmotion
        database, status = self.work(s)
        store_takes(s.teach, database)
        s.teach.status = status
        return status


PANEL_WAIT = 5.0   # seconds a synchronous panel button waits for another database writer


class EIGENMOTION_OT_remove_footage_take(_TakesOperator, bpy.types.Operator):
    """Remove this footage take's entries from the database (the eigenspace is refit)"""

    bl_idname = "eigenmotion.remove_footage_take"
    bl_label = "Remove Footage Take"

    take: IntProperty(name="Take", default=-1, description="Take number to remove")

    def work(self, settings):
        # Synchronous, so it waits only briefly for another writer: the UI must not hang.
        database = remove_takes(preferences.database_path(settings), [self.take],
                                wait=PANEL_WAIT)
        return database, f"removed take {self.take}; {len(database)} entries"


class EIGENMOTION_OT_list_footage_takes(_TakesOperator, bpy.types.Operator):
    """Read the database's footage takes into the list"""

    bl_idname = "eigenmotion.list_footage_takes"
    bl_label = "List Footage Takes"

    def work(self, settings):
        with MotionDatabase.load(preferences.database_path(settings)) as database:
            takes = list_takes(database)
        return database, f"{len(takes)} footage takes"


CLASSES = (EIGENMOTION_OT_add_footage_entries, EIGENMOTION_OT_remove_footage_take,
           EIGENMOTION_OT_list_footage_takes)
