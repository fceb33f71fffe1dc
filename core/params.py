"""Parameters declared once: every default of a template, ring, index and capture.

Each frozen dataclass below is the one home of its defaults. The numeric
classes take them as constructor defaults (:class:`~.method.template.MotionTemplate`,
:class:`~.footage.capture.CaptureAnalyzer`), and the build options, the
command line (argparse) and the Blender settings (PropertyGroups) read their
defaults from here, so a default changes in one place.
"""

from dataclasses import dataclass, fields

from .avatar.body import VARIANTS

__all__ = ["TemplateParams", "RingParams", "IndexParams", "CaptureParams", "FollowParams",
           "VARIANTS", "typed_params"]


@dataclass(frozen=True)
class TemplateParams:
    """Motion template parameters (see :class:`~.method.template.MotionTemplate`)."""

    size: int = 48
    step: int = 2
    mode: str = "both"
    pose_weight: float = 0.3
    phases: int = 2
    weighting: str = "recency"
    margin: float = 0.1
    filter: str | None = None
    filter_sigma: float = 1.0
    min_motion: float = 0.003
    change_threshold: float = 0.12
    smoothing: float = 0.8


@dataclass(frozen=True)
class RingParams:
    """The virtual camera ring of a build (patent Fig. 2)."""

    n_azimuths: int = 12                 # cameras per elevation, at equal angles
    elevations: tuple = (0.0, 30.0)      # degrees, positive looks down
    distance: float = 0.0                # metres; 0 fits every motion in view
    lens: float = 35.0                   # mm, on a 36 mm sensor
    resolution: int = 160                # silhouette side in pixels (square)


@dataclass(frozen=True)
class IndexParams:
    """Eigenspace and B-tree of a build."""

    # Explained-variance fraction (< 1) or a count. 0.90 keeps 91 of the default library's
    # components where 0.95 kept 144: the last ones hold the bundled body's and the ring's
    # own detail, which no footage shares, and only add to every distance. Chosen on the
    # rendered and synthetic benchmarks and the Le2i coffee room, confirmed on the home
    # room (docs/benchmarks.md, "Eigenspace size").
    n_components: float = 0.90
    n_digits: int = 8                    # B-tree key digits
    n_sections: int = 8                  # sections per key digit


@dataclass(frozen=True)
class CaptureParams:
    """How capture cuts footage into windows and windows into segments."""

    window_seconds: tuple = (1.2, 2.0, 2.8)
    stride_seconds: float = 0.28
    min_segment_seconds: float = 0.6
    onset_fraction: float = 0.25  # a window's evidence for a one-shot motion starts here
    switch_seconds: float = 0.2   # a change of label costs this long at one margin unit worse
    max_stretch: float = 2.0      # a one-shot segment lasts at most this times its entry


@dataclass(frozen=True)
class FollowParams:
    """How keying recovers the footage's camera to follow the performer (issue 16)."""

    person_height: float = 1.75   # metres: the scale of the scene, unless the camera's height is given
    field_of_view: float | None = None   # horizontal degrees; None: the footage's own lens, else ...
    unknown_field_of_view: float = 60.0  # ... an unknown camera's (phones, webcams, CCTV)
    camera_height: float = 0.0    # metres above the floor; 0: from the person's height
    camera_pitch: float | None = None   # degrees down; None: fitted, around the matched view's elevation


def typed_params(cls, values):
    """``values`` (an object or a dict) as a JSON-friendly dict of ``cls``'s fields,
    ints and floats cast to their declared type (what a database stores)."""
    get = values.get if isinstance(values, dict) else lambda name: getattr(values, name)
    casts = {int: int, float: float}
    return {f.name: casts.get(f.type, lambda v: v)(get(f.name)) for f in fields(cls)}
