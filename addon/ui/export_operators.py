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
    y_up: bpy.props.BoolProperty(name="Y Up", default=True,
                                 description="Y up, as other tools expect; off: Blender's Z up")

    @classmethod
    def poll(cls, context):
        s = getattr(context.scene, "eigenmotion", None)
        return s is not None and s.capture.target is not None

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def run(self, context):
        target = context.scene.eigenmotion.capture.target
        return f"Exported {export_bvh(target, self.filepath, y_up=self.y_up)}"


CLASSES = (EIGENMOTION_OT_export_bvh,)
