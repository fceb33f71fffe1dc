"""Scene settings of Eigenmotion, one PropertyGroup under ``scene.eigenmotion``."""

import bpy
from bpy.props import IntProperty, PointerProperty, StringProperty


class EIGENMOTION_PG_settings(bpy.types.PropertyGroup):
    """Per-scene Eigenmotion settings and the last database inspection."""

    database_path: StringProperty(
        name="Database",
        description="Motion database file (.sqlite) built by Eigenmotion",
        subtype="FILE_PATH",
        default="",
    )
    database_entries: IntProperty(
        name="Entries", description="Entries in the inspected database", default=0, min=0)
    database_motions: StringProperty(
        name="Motions", description="Motion ids in the inspected database", default="")
    database_status: StringProperty(
        name="Status", description="Result of the last inspection", default="")


def attach():
    """Hang the settings on every scene as a PropertyGroup pointer."""
    bpy.types.Scene.eigenmotion = PointerProperty(type=EIGENMOTION_PG_settings)


def detach():
    del bpy.types.Scene.eigenmotion


CLASSES = (EIGENMOTION_PG_settings,)
