"""Capture › Export BVH: write the character's keyed animation for other tools."""

import bpy

from ..services.bvh_export import export_bvh
from .operator_base import ReportingOperator


class EIGENMOTION_OT_export_bvh(ReportingOperator, bpy.types.Operator):
    """Export the character's captured animation as a BVH file"""

    bl_idname = "eigenmotion.export_bvh"
    bl_label = "Export BVH"
    bl_options = {"REGISTER"}

    filepath: bpy.props.StringProperty(subtype="FILE_PATH", default="capture.bvh")

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "eigenmotion", None)
        return s is not None and s.capture.target is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def run(self, context):
        return f"Exported {export_bvh(context.scene.eigenmotion.capture.target, self.filepath)}"


CLASSES = (EIGENMOTION_OT_export_bvh,)
