"""Operators of the sidebar. Each parses properties, calls one service, reports."""

import bpy

from ..core.errors import EigenmotionError, InputError
from ..core.summary import summarise_database
from . import database_build


def build_options_from_settings(settings):
    """:class:`~.database_build.BuildOptions` from the scene's Eigenmotion settings."""
    try:
        elevations = tuple(float(v) for v in settings.ring_elevations.split(",") if v.strip())
    except ValueError:
        raise InputError(f"elevations must be comma-separated degrees, got "
                         f"{settings.ring_elevations!r}") from None
    variants = tuple(v for v in ("average", "slim", "heavy") if getattr(settings, f"variant_{v}"))
    if not variants:
        raise InputError("choose at least one body variant")
    return database_build.BuildOptions(
        output=bpy.path.abspath(settings.database_path),
        avatar=settings.avatar.name if settings.avatar else "",
        variants=variants,
        actions=tuple(a.strip() for a in settings.actions.split(",") if a.strip()),
        n_azimuths=settings.ring_azimuths, elevations=elevations,
        distance=settings.ring_distance, lens=settings.ring_lens,
        resolution=settings.silhouette_resolution,
        template={"size": settings.template_size, "step": settings.template_step,
                  "filter": None if settings.template_filter == "none" else settings.template_filter})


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


class EIGENMOTION_OT_build_database(bpy.types.Operator):
    """Film the avatar's motions with the camera ring and write the motion database"""

    bl_idname = "eigenmotion.build_database"
    bl_label = "Build Database"
    bl_options = {"REGISTER", "UNDO"}

    _steps = None
    _timer = None

    @classmethod
    def poll(cls, context):
        return context.scene is not None and hasattr(context.scene, "eigenmotion")

    def _options(self, context):
        settings = context.scene.eigenmotion
        if not settings.database_path:
            raise InputError("Choose where to write the motion database first")
        return build_options_from_settings(settings)

    def _finish(self, context, report):
        settings = context.scene.eigenmotion
        settings.build_progress = 1.0
        settings.build_status = (f"{report.entries} entries, {len(report.motions)} motions, "
                                 f"{report.views} views in {report.seconds:.1f} s")
        self.report({"INFO"}, f"Motion database written: {report.path} ({settings.build_status})")

    def execute(self, context):
        # Background mode has no event loop (timers never fire): build synchronously.
        try:
            report = database_build.build(self._options(context))
        except EigenmotionError as exc:
            context.scene.eigenmotion.build_status = str(exc)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self._finish(context, report)
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._steps = database_build.iter_build(self._options(context))
        except EigenmotionError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        wm = context.window_manager
        wm.progress_begin(0, 1)
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        context.scene.eigenmotion.build_status = "starting…"
        return {"RUNNING_MODAL"}

    def _stop(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()

    def modal(self, context, event):
        settings = context.scene.eigenmotion
        if event.type == "ESC":
            self._steps.close()  # restores the scene; nothing is written
            self._stop(context)
            settings.build_status = "cancelled; nothing was written"
            self.report({"WARNING"}, "Database build cancelled; nothing was written")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            step = next(self._steps)
        except StopIteration as done:
            self._stop(context)
            self._finish(context, done.value)
            return {"FINISHED"}
        except EigenmotionError as exc:
            self._stop(context)
            settings.build_status = str(exc)
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        settings.build_progress = step.done / max(step.total, 1)
        settings.build_status = f"{step.done}/{step.total} clip views: {step.message} (Esc cancels)"
        context.window_manager.progress_update(settings.build_progress)
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        return {"RUNNING_MODAL"}


CLASSES = (EIGENMOTION_OT_inspect_database, EIGENMOTION_OT_build_database)
