"""Operators of the sidebar. Each parses properties, calls one service, reports."""

import bpy

from ..core.errors import EigenmotionError
from ..core.summary import summarise_database


class EIGENMOTION_OT_inspect_database(bpy.types.Operator):
    """Open the chosen motion database read-only and show what it contains"""

    bl_idname = "eigenmotion.inspect_database"
    bl_label = "Inspect Database"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "eigenmotion")

    def execute(self, context):
        settings = context.scene.eigenmotion
        path = bpy.path.abspath(settings.database_path)
        if not path:
            self.report({"ERROR"}, "Choose a motion database file first")
            return {"CANCELLED"}
        try:
            summary = summarise_database(path)
        except EigenmotionError as exc:
            settings.database_status = str(exc)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        settings.database_entries = summary["entries"]
        settings.database_motions = ", ".join(summary["motions"])
        settings.database_status = (f"{summary['entries']} entries, {len(summary['motions'])} "
                                    f"motions, {summary['views']} views")
        self.report({"INFO"}, f"Motion database: {settings.database_status}")
        return {"FINISHED"}


CLASSES = (EIGENMOTION_OT_inspect_database,)
