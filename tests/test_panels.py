"""Every panel and list draws: the properties, operators and lists it names exist.

Background mode has no UI to draw into, so each ``draw`` runs against a layout
that checks what it is asked to show, in every state the panels branch on.
"""

from types import SimpleNamespace

import pytest


class CheckingLayout:
    """Duck-typed ``UILayout`` that fails on a property, operator or list that does not exist."""

    def __init__(self, bpy, shown):
        self.bpy, self.shown = bpy, shown
        self.use_property_split = False

    def _child(self, *args, **kwargs):
        return CheckingLayout(self.bpy, self.shown)

    row = column = box = split = _child

    def label(self, text="", icon="NONE"):
        self.shown.append(("label", text))

    def prop(self, data, name, **kwargs):
        assert name in data.bl_rna.properties, f"{type(data).__name__} has no property {name!r}"
        self.shown.append(("prop", name))

    def prop_search(self, data, name, search_data, search_name, **kwargs):
        assert name in data.bl_rna.properties and search_name in search_data.bl_rna.properties
        self.shown.append(("prop", name))

    def operator(self, idname, **kwargs):
        module, op = idname.split(".")
        assert hasattr(getattr(self.bpy.ops, module), op), f"no operator {idname}"
        self.shown.append(("operator", idname))
        return SimpleNamespace()

    def template_list(self, list_type, list_id, data, prop, active_data, active_prop, **kwargs):
        assert hasattr(self.bpy.types, list_type), f"no UIList {list_type}"
        assert prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties
        self.shown.append(("list", list_type))

    def template_icon(self, **kwargs):
        self.shown.append(("icon", kwargs.get("icon_value")))


def draw_all(bpy):
    from eigenmotion.addon.ui import panels

    context = bpy.context
    shown = []
    for cls in panels.CLASSES:
        layout = CheckingLayout(bpy, shown)
        if issubclass(cls, bpy.types.Panel):
            cls.draw(SimpleNamespace(layout=layout), context)
    s = context.scene.eigenmotion
    for cls, items in ((panels.EIGENMOTION_UL_segments, s.capture.segments),
                       (panels.EIGENMOTION_UL_bone_map, s.bone_map.pairs),
                       (panels.EIGENMOTION_UL_takes, s.teach.takes)):
        for item in items:
            cls.draw_item(None, context, CheckingLayout(bpy, shown), s, item, 0, s, "", 0)
    return shown


@pytest.mark.parametrize("state", ["empty", "filled"])
def test_every_panel_and_list_draws(blend, state):
    bpy = blend
    s = bpy.context.scene.eigenmotion
    if state == "filled":
        s.database_path, s.teach.csv = "/tmp/db.sqlite", "/tmp/clips.csv"
        s.build.status = s.database_status = s.teach.status = s.capture.status = "status"
        s.database_motions = "walk, fall"
        seg = s.capture.segments.add()
        seg.motion, seg.use_override = "walk", True
        s.capture.segments.add().motion = "fall"
        pair = s.bone_map.pairs.add()
        pair.avatar, pair.target = "Hips", "pelvis"
        take = s.teach.takes.add()
        take.take, take.motion, take.sources = 0, "fall", "clip.mp4"
        coll = bpy.data.collections.new("C")
        bpy.context.scene.collection.children.link(coll)
        from eigenmotion.addon.services.avatar import build_armature

        s.capture.target = build_armature(coll)
    shown = draw_all(bpy)
    operators = {name for kind, name in shown if kind == "operator"}
    assert {"eigenmotion.build_database", "eigenmotion.inspect_database",
            "eigenmotion.add_footage_entries", "eigenmotion.capture_footage",
            "eigenmotion.fill_bone_map"} <= operators
    if state == "filled":
        assert {"eigenmotion.rekey_segments", "eigenmotion.export_bvh",
                "eigenmotion.remove_footage_take"} <= operators
        assert ("prop", "frame_base") in shown and ("prop", "motion") not in shown
    else:
        assert ("prop", "motion") in shown
        assert any(kind == "label" and text.startswith("Default: ") for kind, text in shown)
