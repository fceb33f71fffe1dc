"""Sidebar panels: 3D View › Sidebar › Eigenmotion."""

import bpy


class _EigenmotionPanel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Eigenmotion"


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
        layout.operator("eigenmotion.inspect_database", icon="VIEWZOOM")
        if settings.database_status:
            box = layout.box()
            box.label(text=settings.database_status)
            if settings.database_motions:
                box.label(text=settings.database_motions)


CLASSES = (EIGENMOTION_PT_main, EIGENMOTION_PT_database)
