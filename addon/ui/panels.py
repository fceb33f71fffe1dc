"""Sidebar panels: 3D View › Sidebar › Eigenmotion."""

import bpy

from ...core.footage.capture import match_confidence
from . import preferences


class _EigenmotionPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = preferences.DEFAULT_TAB  # the preferences can move the panels to another tab


class EIGENMOTION_PT_main(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_main"
    bl_label = "Eigenmotion"

    def draw(self, context):
        self.layout.label(text="Motion capture from one video", icon="ARMATURE_DATA")


class EIGENMOTION_PT_database(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_database"
    bl_label = "Database"
    bl_parent_id = "EIGENMOTION_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.eigenmotion
        layout.prop(settings, "database_path", text="")
        if not settings.database_path:
            layout.label(text=f"Default: {preferences.default_database(context)}", icon="INFO")
        row = layout.row(align=True)
        row.operator("eigenmotion.build_database", icon="RENDER_ANIMATION")
        row.operator("eigenmotion.inspect_database", icon="VIEWZOOM")
        if settings.build.status:
            layout.label(text=settings.build.status)
        if settings.database_status:
            box = layout.box()
            box.label(text=settings.database_status)
            if settings.database_motions:
                box.label(text=settings.database_motions)


class EIGENMOTION_UL_takes(bpy.types.UIList):
    """Footage takes of the database, each with a remove button."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_property,
                  index=0, flt_flag=0):
        row = layout.row(align=True)
        row.label(text=f"{item.take}: {item.motion}", icon="FILE_MOVIE")
        row.label(text=f"{item.frame_start}-{item.frame_end} ({item.entries})")
        row.label(text=item.sources)
        row.operator("eigenmotion.remove_footage_take", text="", icon="X").take = item.take


class EIGENMOTION_PT_add_footage(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_add_footage"
    bl_label = "Add Footage"
    bl_parent_id = "EIGENMOTION_PT_database"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        t = context.scene.eigenmotion.teach
        layout.prop(t, "csv")
        if t.csv:
            layout.prop(t, "frame_base")
        else:
            layout.prop(t, "footage")
            layout.prop(t, "motion")
            layout.prop(t, "action")
            col = layout.column(align=True)
            col.prop(t, "start")
            col.prop(t, "end")
            col = layout.column(align=True, heading="Camera")
            col.prop(t, "azimuth")
            col.prop(t, "elevation")
        layout.use_property_split = False
        row = layout.row(align=True)
        row.operator("eigenmotion.add_footage_entries", icon="ADD")
        row.operator("eigenmotion.list_footage_takes", text="", icon="FILE_REFRESH")
        if t.status:
            layout.label(text=t.status)
        layout.template_list("EIGENMOTION_UL_takes", "", t, "takes", t, "take_index", rows=3)


class EIGENMOTION_PT_build(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_build"
    bl_label = "Build Options"
    bl_parent_id = "EIGENMOTION_PT_database"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        b = context.scene.eigenmotion.build
        layout.use_property_split = True
        layout.prop(b, "avatar")
        layout.row(align=True, heading="Variants").prop(b, "variants", toggle=True)
        layout.prop(b, "actions")
        col = layout.column(heading="Camera Ring")
        for name in ("azimuths", "elevations", "distance", "lens", "resolution"):
            col.prop(b, name)
        col = layout.column(heading="Template")
        for name in ("template_size", "template_step", "template_phases", "template_filter"):
            col.prop(b, name)
        layout.prop(b, "calibrate_threshold")
        layout.prop(b, "replace_footage")


class EIGENMOTION_UL_segments(bpy.types.UIList):
    """Captured segments: frames, motion (or its override), distance / threshold."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.label(text=f"{item.start_frame}-{item.end_frame}")
        if item.use_override:
            row.prop(item, "override", text="")
        else:
            row.label(text=item.motion, icon="CHECKMARK" if item.accepted else "QUESTION")
        # Distance against the threshold it was judged by (each motion has its own), and
        # how sure that makes the match.
        if item.threshold > 0:
            sure = match_confidence(item.distance, item.threshold) if item.accepted else 0.0
            row.label(text=f"{item.distance:.2f} / {item.threshold:.2f}  {sure:.0%}")
        else:
            row.label(text=f"{item.distance:.2f}")
        row.prop(item, "use_override", text="", icon="GREASEPENCIL")


class EIGENMOTION_PT_capture(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_capture"
    bl_label = "Capture"
    bl_parent_id = "EIGENMOTION_PT_main"

    def draw(self, context):
        layout = self.layout
        s = context.scene.eigenmotion.capture
        layout.prop(s, "footage_path", text="")
        layout.prop(s, "footage_clip")
        row = layout.row(align=True)
        row.prop(s, "start")
        row.prop(s, "end")
        layout.prop(s, "plate_path")
        layout.prop(s, "target")
        layout.prop(s, "use_nla")
        layout.operator("eigenmotion.capture_footage", icon="TRACKING")
        if s.status:
            layout.label(text=s.status)
        if len(s.segments):
            layout.template_list("EIGENMOTION_UL_segments", "", s, "segments", s,
                                 "segment_index", rows=5)
            image = bpy.data.images.get(f"EM_preview_{s.segment_index:02d}")
            if image is not None:
                box = layout.box()
                box.label(text="Top: footage template · bottom: matched entry (motion | posture)")
                box.template_icon(icon_value=image.preview_ensure().icon_id, scale=8)
            row = layout.row(align=True)
            row.operator("eigenmotion.rekey_segments", icon="FILE_REFRESH")
            row.operator("eigenmotion.export_bvh", icon="EXPORT")


class EIGENMOTION_UL_bone_map(bpy.types.UIList):
    """Avatar bone → character bone."""

    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index):
        row = layout.row(align=True)
        row.label(text=item.avatar)
        target = context.scene.eigenmotion.capture.target
        if target is not None:
            row.prop_search(item, "target", target.data, "bones", text="")
        else:
            row.prop(item, "target", text="")


class EIGENMOTION_PT_bone_map(_EigenmotionPanel, bpy.types.Panel):
    bl_idname = "EIGENMOTION_PT_bone_map"
    bl_label = "Bone Map"
    bl_parent_id = "EIGENMOTION_PT_capture"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        m = context.scene.eigenmotion.bone_map
        row = layout.row(align=True)
        row.prop(m, "preset", text="")
        row.operator("eigenmotion.fill_bone_map", text="Fill")
        layout.template_list("EIGENMOTION_UL_bone_map", "", m, "pairs", m, "index", rows=6)
        layout.prop(m, "path", text="")
        row = layout.row(align=True)
        row.operator("eigenmotion.load_bone_map", icon="IMPORT")
        row.operator("eigenmotion.save_bone_map", icon="EXPORT")
        if not len(m.pairs):
            layout.label(text="Empty: the preset that fits the character is used", icon="INFO")


class EIGENMOTION_PT_footage_camera(_EigenmotionPanel, bpy.types.Panel):
    """How keying places the character: the footage's camera, fitted or given."""

    bl_idname = "EIGENMOTION_PT_footage_camera"
    bl_label = "Footage Camera"
    bl_parent_id = "EIGENMOTION_PT_capture"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        s = context.scene.eigenmotion.capture
        layout.use_property_split = True
        layout.prop(s, "person_height")
        for use, value, heading in (("use_field_of_view", "field_of_view", "Field of View"),
                                    ("use_camera_pitch", "camera_pitch", "Tilt")):
            row = layout.row(heading=heading)
            row.prop(s, use, text="")
            sub = row.row()
            sub.active = getattr(s, use)
            sub.prop(s, value, text="")
        layout.prop(s, "camera_height")


CLASSES = (EIGENMOTION_PT_main, EIGENMOTION_PT_database, EIGENMOTION_UL_takes,
           EIGENMOTION_PT_add_footage, EIGENMOTION_PT_build,
           EIGENMOTION_UL_segments, EIGENMOTION_PT_capture, EIGENMOTION_UL_bone_map,
           EIGENMOTION_PT_bone_map, EIGENMOTION_PT_footage_camera)
