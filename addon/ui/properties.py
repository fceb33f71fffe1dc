"""Scene settings of Eigenmotion: ``scene.eigenmotion`` and one group per panel.

``scene.eigenmotion`` holds the database and its inspection; ``.build``
(Build Options), ``.teach`` (Add Footage), ``.capture`` (Capture) and
``.bone_map`` (Bone Map) are nested PointerProperty groups. Defaults come from
:mod:`...core.params`, body variants from :data:`...core.params.VARIANTS`, and
every EnumProperty's item list is built once, at import.
"""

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

from ...core.avatar.motion_library import MOTION_IDS, motion_spec
from ...core.params import VARIANTS, FollowParams, RingParams, TemplateParams
from ...core.transfer.avatar_to_character import TARGET_MAPS

_RING, _TEMPLATE, _FOLLOW = RingParams(), TemplateParams(), FollowParams()

# Item lists built once: Blender warns that lists returned fresh from a callback misbehave.
MOTION_ITEMS = tuple([(m, motion_spec(m).label, motion_spec(m).description) for m in MOTION_IDS]
                     + [("still", "Still", "No motion"),
                        ("unknown", "Unknown", "Not in the database")])
VARIANT_ITEMS = tuple((v, v.title(), f"Film the {v!r} body variant (shape key)")
                      for v in VARIANTS)
PRESET_ITEMS = (("AUTO", "Auto-detect", "Pick the preset that fits the bone names"),) + tuple(
    (k, k.replace("_", " ").title(), f"The {k} naming convention") for k in TARGET_MAPS)
FILTER_ITEMS = (("none", "None", "No edge filter"), ("log", "LoG", "Laplacian of Gaussian"),
                ("sobel", "Sobel", "Sobel gradient magnitude"))


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


class EIGENMOTION_PG_segment(bpy.types.PropertyGroup):
    """One captured segment, as the panel lists it (the motion can be overridden)."""

    motion: StringProperty(name="Motion", description="Matched database motion id")
    override: EnumProperty(name="Key As", items=MOTION_ITEMS,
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


class EIGENMOTION_PG_build(bpy.types.PropertyGroup):
    """Database › Build Options, and the last build's progress."""

    avatar: PointerProperty(
        name="Avatar", type=bpy.types.Object, poll=_is_armature,
        description="Armature to film (with the meshes it deforms); empty: the bundled avatar")
    variants: EnumProperty(name="Variants", items=VARIANT_ITEMS, options={"ENUM_FLAG"},
                           default={VARIANTS[0]}, description="Body variants to film")
    actions: StringProperty(
        name="Actions", default="",
        description="Comma-separated action names or library motion ids; empty: the whole library")
    azimuths: IntProperty(name="Azimuths", default=_RING.n_azimuths, min=1, max=72,
                          description="Ring cameras per elevation, at equal angles")
    elevations: StringProperty(
        name="Elevations", default=", ".join(f"{e:g}" for e in _RING.elevations),
        description="Comma-separated camera elevations in degrees (positive: looking down)")
    distance: FloatProperty(name="Distance", default=_RING.distance, min=0.0, unit="LENGTH",
                            description="Ring radius; 0 fits every motion in view")
    lens: FloatProperty(name="Focal Length", default=_RING.lens, min=1.0, max=500.0,
                        description="Ring cameras' focal length (mm, 36 mm sensor)")
    resolution: IntProperty(name="Resolution", default=_RING.resolution, min=32, max=1024,
                            description="Silhouette size in pixels (square)")
    template_size: IntProperty(name="Template Size", default=_TEMPLATE.size, min=8, max=256,
                               description="Side of the motion template image")
    template_step: IntProperty(name="Frame Step", default=_TEMPLATE.step, min=1, max=6,
                               description="Difference images compare frames t and t + step")
    template_phases: IntProperty(name="Phases", default=_TEMPLATE.phases, min=1, max=8,
                                 description="Parts of a clip overlaid separately and placed "
                                             "side by side (1 = one overlay, as in the patent)")
    template_filter: EnumProperty(name="Filter", default=_TEMPLATE.filter or "none",
                                  items=FILTER_ITEMS,
                                  description="Edge filter applied to each template")
    calibrate_threshold: BoolProperty(
        name="Calibrate Threshold", default=True,
        description="Store an acceptance distance per motion, calibrated on the ring (95 % of "
                    "the views between ring cameras accepted); off: every nearest motion is "
                    "accepted")
    replace_footage: BoolProperty(
        name="Replace Footage Takes", default=False,
        description="Build over a database that holds footage takes (they are lost); off: such "
                    "a database is refused")
    progress: FloatProperty(name="Progress", default=0.0, min=0.0, max=1.0, subtype="FACTOR")
    status: StringProperty(name="Build Status", default="")


class EIGENMOTION_PG_teach(bpy.types.PropertyGroup):
    """Database › Add Footage: the labelled clip (or clip list) and the database's takes."""

    footage: StringProperty(
        name="Footage", subtype="FILE_PATH", default="",
        description="Video (or image folder) of a person performing one motion")
    csv: StringProperty(
        name="Clip List", subtype="FILE_PATH", default="",
        description="CSV of labelled clips (video, motion, start, end[, azimuth, elevation, "
                    "action]); used instead of the single clip when set")
    frame_base: IntProperty(name="CSV First Frame", default=0, min=0, max=1,
                            description="Frame numbering of the CSV: 0- or 1-based")
    motion: StringProperty(name="Motion", default="fall", description="Motion id the clip shows")
    action: StringProperty(
        name="Action", default="",
        description="3D action capture keys for this motion (empty: the library's EM_<motion>)")
    start: IntProperty(name="First Frame", default=0, min=0,
                       description="First labelled frame (0-based)")
    end: IntProperty(name="Last Frame", default=-1, min=-1,
                     description="Last labelled frame (inclusive); -1: to the end")
    azimuth: FloatProperty(name="Azimuth", default=0.0,
                           description="Direction of the camera around the person (deg)")
    elevation: FloatProperty(name="Elevation", default=0.0,
                             description="Camera elevation (deg, positive looks down)")
    takes: CollectionProperty(type=EIGENMOTION_PG_take)
    take_index: IntProperty(name="Take", default=0)
    status: StringProperty(name="Add Footage Status", default="")


class EIGENMOTION_PG_capture(bpy.types.PropertyGroup):
    """Capture: the footage, the character, and the segments of the last capture."""

    footage_path: StringProperty(name="Footage", subtype="FILE_PATH", default="",
                                 description="Video file or image-sequence folder of one person")
    footage_clip: PointerProperty(name="Movie Clip", type=bpy.types.MovieClip,
                                  description="Use a Movie Clip of this file as the footage")
    start: IntProperty(name="First Frame", default=0, min=0,
                       description="First footage frame to capture (0-based)")
    end: IntProperty(name="Last Frame", default=-1, min=-1,
                     description="Last footage frame (inclusive); -1: to the end")
    plate_path: StringProperty(name="Background Plate", subtype="FILE_PATH", default="",
                               description="Optional clean background image of the same camera")
    target: PointerProperty(name="Character", type=bpy.types.Object, poll=_is_armature,
                            description="Armature to key the captured motion onto")
    use_nla: BoolProperty(name="NLA Strips", default=False,
                          description="One NLA strip per segment, blending in, instead of one "
                                      "baked action")
    person_height: FloatProperty(
        name="Person Height", default=_FOLLOW.person_height, min=0.5, max=2.5, unit="LENGTH",
        description="Height of the person in the footage: the scale of the matched camera")
    use_field_of_view: BoolProperty(
        name="Set Field of View", default=False,
        description="Give the camera's field of view instead of the lens the footage records "
                    "(else the one the room's straight edges pin, else that of an unknown phone, "
                    "webcam or CCTV camera)")
    field_of_view: FloatProperty(
        name="Field of View", default=_FOLLOW.unknown_field_of_view, min=1.0, max=170.0,
        description="Horizontal field of view of the footage's camera (deg)")
    camera_height: FloatProperty(
        name="Camera Height", default=_FOLLOW.camera_height, min=0.0, unit="LENGTH",
        description="Height of the footage's camera above the floor; 0: from the person's height")
    use_camera_pitch: BoolProperty(
        name="Set Camera Tilt", default=False,
        description="Give the camera's downward tilt instead of fitting it to the footage")
    camera_pitch: FloatProperty(name="Camera Tilt", default=15.0, min=-60.0, max=89.0,
                                description="Downward tilt of the footage's camera (deg)")
    fps: FloatProperty(name="Footage fps", default=0.0)
    frames: IntProperty(name="Footage frames", default=0)
    footage_doc: StringProperty(
        name="Footage Track", default="",
        description="The last capture's footage, frame rate, size and person track (JSON), "
                    "which re-keying follows")
    segments: CollectionProperty(type=EIGENMOTION_PG_segment)
    segment_index: IntProperty(name="Segment", default=0)
    status: StringProperty(name="Capture Status", default="")


class EIGENMOTION_PG_bone_map(bpy.types.PropertyGroup):
    """Capture › Bone Map: which character bone plays each avatar bone."""

    pairs: CollectionProperty(type=EIGENMOTION_PG_bone_pair)
    index: IntProperty(name="Bone", default=0)
    preset: EnumProperty(name="Preset", items=PRESET_ITEMS,
                         description="Bone-map preset to fill the table from")
    path: StringProperty(name="Bone Map File", subtype="FILE_PATH", default="",
                         description="JSON file to save the bone map to or load it from")


class EIGENMOTION_PG_settings(bpy.types.PropertyGroup):
    """Per-scene Eigenmotion settings: the database, and one group per panel."""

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
    build: PointerProperty(type=EIGENMOTION_PG_build)
    teach: PointerProperty(type=EIGENMOTION_PG_teach)
    capture: PointerProperty(type=EIGENMOTION_PG_capture)
    bone_map: PointerProperty(type=EIGENMOTION_PG_bone_map)


def has_settings(context):
    """Whether the context has a scene with Eigenmotion settings (the operators' poll)."""
    return context.scene is not None and hasattr(context.scene, "eigenmotion")


def attach():
    """Hang the settings on every scene as a PropertyGroup pointer."""
    bpy.types.Scene.eigenmotion = PointerProperty(type=EIGENMOTION_PG_settings)


def detach():
    del bpy.types.Scene.eigenmotion


CLASSES = (EIGENMOTION_PG_segment, EIGENMOTION_PG_bone_pair, EIGENMOTION_PG_take,
           EIGENMOTION_PG_build, EIGENMOTION_PG_teach, EIGENMOTION_PG_capture,
           EIGENMOTION_PG_bone_map, EIGENMOTION_PG_settings)
