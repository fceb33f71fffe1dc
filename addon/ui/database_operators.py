"""Database operators: build a database, inspect one."""

import bpy

from ...core.errors import InputError
from ...core.method.summary import summarise_database
from ..services import database_build
from . import preferences
from .operator_base import JobOperator, ReportingOperator


def build_options_from_settings(settings):
    """:class:`~..services.database_build.BuildOptions` from the scene's Eigenmotion settings
    (an empty Database field writes the default database of the preferences' folder)."""
    try:
        elevations = tuple(float(v) for v in settings.ring_elevations.split(",") if v.strip())
    except ValueError:
        raise InputError(f"elevations must be comma-separated degrees, got "
                         f"{settings.ring_elevations!r}") from None
    variants = tuple(v for v in ("average", "slim", "heavy") if getattr(settings, f"variant_{v}"))
    if not variants:
        raise InputError("choose at least one body variant")
    return database_build.BuildOptions(
        output=preferences.database_path(settings, create=True),
        avatar=settings.avatar.name if settings.avatar else "",
        variants=variants,
        actions=tuple(a.strip() for a in settings.actions.split(",") if a.strip()),
        n_azimuths=settings.ring_azimuths, elevations=elevations,
        distance=settings.ring_distance, lens=settings.ring_lens,
        resolution=settings.silhouette_resolution,
        template={"size": settings.template_size, "step": settings.template_step,
                  "phases": settings.template_phases,
                  "filter": None if settings.template_filter == "none" else settings.template_filter},
        threshold="views" if settings.calibrate_threshold else None)


class EIGENMOTION_OT_inspect_database(ReportingOperator, bpy.types.Operator):
    """Open the chosen motion database read-only and show what it contains"""

    bl_idname = "eigenmotion.inspect_database"
    bl_label = "Inspect Database"

    def set_status(self, context, text):
        context.scene.eigenmotion.database_status = text

    def run(self, context):
        settings = context.scene.eigenmotion
        summary = summarise_database(preferences.database_path(settings))
        settings.database_entries = summary["entries"]
        settings.database_motions = ", ".join(summary["motions"])
        settings.database_status = (f"{summary['entries']} entries, {len(summary['motions'])} "
                                    f"motions, {summary['views']} views")
        return f"Motion database: {settings.database_status}"


class EIGENMOTION_OT_build_database(JobOperator, bpy.types.Operator):
    """Film the avatar's motions with the camera ring and write the motion database"""

    bl_idname = "eigenmotion.build_database"
    bl_label = "Build Database"

    def steps(self, context):
        return database_build.iter_build(build_options_from_settings(context.scene.eigenmotion))

    def show_progress(self, context, progress):
        settings = context.scene.eigenmotion
        settings.build_progress = progress.fraction
        settings.build_status = (f"{progress.done}/{progress.total} clip views: "
                                 f"{progress.message} (Esc cancels)")
        return settings.build_progress

    def set_status(self, context, text):
        context.scene.eigenmotion.build_status = text

    def finish(self, context, report):
        settings = context.scene.eigenmotion
        settings.build_progress = 1.0
        settings.build_status = (f"{report.entries} entries, {len(report.motions)} motions, "
                                 f"{report.views} views in {report.seconds:.1f} s")
        return f"Motion database written: {report.path} ({settings.build_status})"


CLASSES = (EIGENMOTION_OT_inspect_database, EIGENMOTION_OT_build_database)
