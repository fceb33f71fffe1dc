"""Scene settings of Eigenmotion, one PropertyGroup under ``scene.eigenmotion``."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


def _motion_items(_self, _context):
    from ...core.avatar.motion_library import MOTION_IDS, motion_spec

    items = [(m, motion_spec(m).label, motion_spec(m).description) for m in MOTION_IDS]
    return items + [("still", "Still", "No motion"), ("unknown", "Unknown", "Not in the database")]


class EIGENMOTION_PG_segment(bpy.types.PropertyGroup):
    """One captured segment, as the panel lists it (the motion can be overridden)."""

    motion: StringProperty(name="Motion", description="Matched database motion id")
    override: EnumProperty(name="Key As", items=_motion_items,
                           description="Motion to key for this segment when re-keying")
    use_override: BoolProperty(name="Override", default=False,
                               description="Key the chosen motion instead of the matched one")
    start_frame: IntProperty(name="Start", description="First footage frame (0-based)")
    end_frame: IntProperty(name="End", description="Last footage frame (inclusive)")
    distance: FloatProperty(name="Distance", description="Eigenspace distance of the match")
    accepted: BoolProperty(name="Accepted", description="Distance under the threshold")
    threshold: FloatProperty(name="Threshold", description="Acceptance distance the segment was "
                             "judged by: its nearest motion's own (0: none stored)")
    azimuth: FloatProperty(name="Azimuth", description="Matched ring camera azimuth (deg)")
    elevation: FloatProperty(name="Elevation", description="Matched ring camera elevation (deg)")


class EIGENMOTION_PG_bone_pair(bpy.types.PropertyGroup):
    """One row of the bone map: which character bone plays an avatar bone."""

    avatar: StringProperty(name="Avatar Bone", description="Bone of the Eigenmotion avatar")
    target: StringProperty(name="Character Bone", description="Bone of your character")


class EIGENMOTION_PG_take(bpy.types.PropertyGroup):
    """One footage take of the database (the entries cut from one labelled clip)."""

    take: IntProperty(name="Take", description="Take number in the database")
    motion: StringProperty(name="Motion", description="Motion id the take teaches")
    frame_start: IntProperty(name="Start", description="First frame its windows cover")
    frame_end: IntProperty(name="End", description="Last frame its windows cover")
    entries: IntProperty(name="Entries", description="Database entries cut from it")
    sources: StringProperty(name="Videos", description="Video file(s) of the take")


def _preset_items(_self, _context):
    from ...core.transfer.avatar_to_character import TARGET_MAPS

    return [("AUTO", "Auto-detect", "Pick the preset that fits the bone names")] + [
        (k, k.replace("_", " ").title(), f"The {k} naming convention") for k in TARGET_MAPS]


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

    # -- footage entries (Database › Add Footage) -----------------------------
    teach_footage: StringProperty(
        name="Footage", subtype="FILE_PATH", default="",
        description="Video (or image folder) of a person performing one motion")
    teach_csv: StringProperty(
        name="Clip List", subtype="FILE_PATH", default="",
        description="CSV of labelled clips (video, motion, start, end[, azimuth, elevation, "
                    "action]); used instead of the single clip when set")
    teach_frame_base: IntProperty(name="CSV First Frame", default=0, min=0, max=1,
                                  description="Frame numbering of the CSV: 0- or 1-based")
    teach_motion: StringProperty(name="Motion", default="fall",
                                 description="Motion id the clip shows")
    teach_action: StringProperty(
        name="Action", default="",
        description="3D action capture keys for this motion (empty: the library's EM_<motion>)")
    teach_start: IntProperty(name="First Frame", default=0, min=0,
                             description="First labelled frame (0-based)")
    teach_end: IntProperty(name="Last Frame", default=-1, min=-1,
                           description="Last labelled frame (inclusive); -1: to the end")
    teach_azimuth: FloatProperty(name="Azimuth", default=0.0,
                                 description="Direction of the camera around the person (deg)")
    teach_elevation: FloatProperty(name="Elevation", default=0.0,
                                   description="Camera elevation (deg, positive looks down)")
    footage_takes: CollectionProperty(type=EIGENMOTION_PG_take)
    footage_take_index: IntProperty(name="Take", default=0)
    teach_status: StringProperty(name="Add Footage Status", default="")

    # -- database build -----------------------------------------------------
    avatar: PointerProperty(
        name="Avatar", type=bpy.types.Object, poll=_is_armature,
        description="Armature to film (with the meshes it deforms); empty: the bundled avatar")
    variant_average: BoolProperty(name="Average", default=True,
                                  description="Film the average body")
    variant_slim: BoolProperty(name="Slim", default=False,
                               description="Also film the 'slim' shape-key variant")
    variant_heavy: BoolProperty(name="Heavy", default=False,
                                description="Also film the 'heavy' shape-key variant")
    actions: StringProperty(
        name="Actions", default="",
        description="Comma-separated action names or library motion ids; empty: the whole library")
    ring_azimuths: IntProperty(name="Azimuths", default=12, min=1, max=72,
                               description="Ring cameras per elevation, at equal angles")
    ring_elevations: StringProperty(
        name="Elevations", default="0, 30",
        description="Comma-separated camera elevations in degrees (positive: looking down)")
    ring_distance: FloatProperty(name="Distance", default=0.0, min=0.0, unit="LENGTH",
                                 description="Ring radius; 0 fits every motion in view")
    ring_lens: FloatProperty(name="Focal Length", default=35.0, min=1.0, max=500.0,
                             description="Ring cameras' focal length (mm, 36 mm sensor)")
    silhouette_resolution: IntProperty(name="Resolution", default=160, min=32, max=1024,
                                       description="Silhouette size in pixels (square)")
    template_size: IntProperty(name="Template Size", default=48, min=8, max=256,
                               description="Side of the motion template image")
    template_step: IntProperty(name="Frame Step", default=2, min=1, max=6,
                               description="Difference images compare frames t and t + step")
    template_phases: IntProperty(name="Phases", default=2, min=1, max=8,
                                 description="Parts of a clip overlaid separately and placed "
                                             "side by side (1 = one overlay, as in the patent)")
    template_filter: EnumProperty(
        name="Filter", default="none",
        items=[("none", "None", "No edge filter"), ("log", "LoG", "Laplacian of Gaussian"),
               ("sobel", "Sobel", "Sobel gradient magnitude")],
        description="Edge filter applied to each template")
    calibrate_threshold: BoolProperty(
        name="Calibrate Threshold", default=True,
        description="Store an acceptance distance per motion, calibrated on the ring (95 % of "
                    "the views between ring cameras accepted); off: every nearest motion is "
                    "accepted")
    build_progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0,
                                  subtype="FACTOR")
    build_status: StringProperty(name="Build Status", default="")

    # -- capture ------------------------------------------------------------
    footage_path: StringProperty(name="Footage", subtype="FILE_PATH", default="",
                                 description="Video file or image-sequence folder of one person")
    footage_clip: PointerProperty(name="Movie Clip", type=bpy.types.MovieClip,
                                  description="Use a Movie Clip of this file as the footage")
    footage_start: IntProperty(name="First Frame", default=0, min=0,
                               description="First footage frame to capture (0-based)")
    footage_end: IntProperty(name="Last Frame", default=-1, min=-1,
                             description="Last footage frame (inclusive); -1: to the end")
    plate_path: StringProperty(name="Background Plate", subtype="FILE_PATH", default="",
                               description="Optional clean background image of the same camera")
    target: PointerProperty(name="Character", type=bpy.types.Object, poll=_is_armature,
                            description="Armature to key the captured motion onto")
    use_nla: BoolProperty(name="NLA Strips", default=False,
                          description="One NLA strip per segment, blending in, instead of one "
                                      "baked action")
    footage_fps: FloatProperty(name="Footage fps", default=0.0)
    footage_frames: IntProperty(name="Footage frames", default=0)
    segments: CollectionProperty(type=EIGENMOTION_PG_segment)
    bone_map: CollectionProperty(type=EIGENMOTION_PG_bone_pair)
    bone_map_index: IntProperty(name="Bone", default=0)
    bone_map_preset: EnumProperty(name="Preset", items=_preset_items,
                                  description="Bone-map preset to fill the table from")
    bone_map_path: StringProperty(name="Bone Map File", subtype="FILE_PATH", default="",
                                  description="JSON file to save the bone map to or load it from")
    segment_index: IntProperty(name="Segment", default=0)
    capture_status: StringProperty(name="Capture Status", default="")


def has_settings(context):
    """Whether the context has a scene with Eigenmotion settings (the operators' poll)."""
    return context.scene is not None and hasattr(context.scene, "eigenmotion")


def attach():
    """Hang the settings on every scene as a PropertyGroup pointer."""
    bpy.types.Scene.eigenmotion = PointerProperty(type=EIGENMOTION_PG_settings)


def detach():
    del bpy.types.Scene.eigenmotion


CLASSES = (EIGENMOTION_PG_segment, EIGENMOTION_PG_bone_pair, EIGENMOTION_PG_take,
           EIGENMOTION_PG_settings)
