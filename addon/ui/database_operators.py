"""Database operators: build a database, inspect one."""

import bpy

from ...core.errors import InputError
from ...core.method.build import BuildOptions
from ...core.method.summary import summarise_database
from ...core.params import VARIANTS
from ..services import database_build
from . import preferences
from .operator_base import JobOperator, ReportingOperator


def build_options_from_settings(settings):
    """:class:`~...core.method.build.BuildOptions` from the scene's Eigenmotion settings
    (an empty Database field writes the default database of the preferences' folder)."""
    b = settings.build
    try:
        elevations = tuple(float(v) for v in b.elevations.split(",") if v.strip())
    except ValueError:
        raise InputError(f"elevations must be comma-separated degrees, got "
                         f"{b.elevations!r}") from None
    variants = tuple(v for v in VARIANTS if v in b.variants)
    if not variants:
        raise InputError("choose at least one body variant")
    return BuildOptions(
        output=preferences.database_path(settings, create=True),
        avatar=b.avatar.name if b.avatar else "",
        variants=variants,
        actions=tuple(a.strip() for a in b.actions.split(",") if a.strip()),
        n_azimuths=b.azimuths, elevations=elevations, distance=b.distance, lens=b.lens,
        resolution=b.resolution,
        template={"size": b.template_size, "step": b.template_step,
                  "phases": b.template_phases,
                  "filter": None if b.template_filter == "none" else b.template_filter},
        threshold="views" if b.calibrate_threshold else None, force=b.replace_footage)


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
        b = context.scene.eigenmotion.build
        b.progress = progress.fraction
        b.status = f"{progress.done}/{progress.total} clip views: {progress.message} (Esc cancels)"
        return b.progress

    def set_status(self, context, text):
        context.scene.eigenmotion.build.status = text

    def finish(self, context, report):
        b = context.scene.eigenmotion.build
        b.progress = 1.0
        b.status = (f"{report.entries} entries, {len(report.motions)} motions, "
                    f"{report.views} views in {report.seconds:.1f} s")
        return f"Motion database written: {report.path} ({b.status})"


CLASSES = (EIGENMOTION_OT_inspect_database, EIGENMOTION_OT_build_database)
