"""Silhouette clips → a motion database: the numeric half of a database build.

A build films every (motion, body variant) clip with every ring camera; that
filming is Blender's (``addon/services/database_build.py``). Everything after
"the silhouettes of a clip" is here: one motion template per (clip, camera),
the entries, the eigenspace, the B-tree and the acceptance thresholds
calibrated on the ring. A camera that sees no motion (a wave seen edge-on)
contributes no entry; a clip no camera sees move is an error.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, StillMotionError
from ..params import IndexParams, RingParams
from ..safe_write import check_output
from ..writer_lock import DEFAULT_WAIT
from .database import Entry, build_database
from .database_file import MOTION_DATABASE, footage_takes
from .matcher import view_threshold, view_thresholds
from .template import MotionTemplate

__all__ = ["BuildOptions", "ClipDatabaseBuilder"]


@dataclass
class BuildOptions:
    """Everything a database build needs; defaults build the bundled library.

    Ring and index defaults come from :class:`~..params.RingParams` and
    :class:`~..params.IndexParams`; ``template`` holds
    :class:`~.template.MotionTemplate` parameters that differ from its defaults.
    """

    output: str
    avatar: str = ""                    # armature object; "" = the bundled avatar
    variants: tuple = ("average",)      # shape-key variants of the body to film
    actions: tuple = ()                 # action names; () = the library's basic motions
    library: bool = True                # with actions=(): film the bundled library
    bvh: tuple = ()                     # BVH specs "[MOTION=]PATH[:START-END]" (files or folders)
    bvh_window: int = 0                 # cut BVH takes into windows of this many frames (30 fps)
    bvh_stride: int = 0                 # frames between window starts (0 = window)
    n_azimuths: int = RingParams.n_azimuths
    elevations: tuple = RingParams.elevations
    distance: float = RingParams.distance
    lens: float = RingParams.lens
    resolution: int = RingParams.resolution
    template: dict = field(default_factory=dict)
    n_components: float = IndexParams.n_components
    n_digits: int = IndexParams.n_digits
    n_sections: int = IndexParams.n_sections
    threshold: object = "views"         # "views": calibrated on the ring, per motion; None; a float
    force: bool = False                 # replace a database that holds footage takes
    wait: float = DEFAULT_WAIT          # seconds to wait for another writer of the output

    def validated(self):
        """The options' MotionTemplate, after checking what needs no scene.

        Raises
        ------
        InputError
            A ring without cameras, a bad threshold or bad template parameters.
        """
        template = MotionTemplate(**self.template)
        if self.n_azimuths < 1 or not self.elevations:
            raise InputError("the camera ring needs at least one azimuth and one elevation")
        if self.threshold not in (None, "views") and not (
                isinstance(self.threshold, (int, float)) and self.threshold > 0):
            raise InputError(f"threshold must be 'views', None or a positive distance, "
                             f"got {self.threshold!r}")
        return template

    def checked_output(self, inputs=()):
        """The database file to write, refused before any filming (see
        :func:`~..safe_write.check_output`; ``inputs`` are (role, path) read by the build).

        Run again under the output's writer lock: a database that holds footage takes
        (or is too damaged to tell) is replaced only with ``force``.
        """
        target = check_output(self.output, "the database", MOTION_DATABASE, inputs)
        if target.exists() and not self.force:
            takes = footage_takes(target)
            if takes != 0:
                held = "footage takes it cannot read" if takes is None else \
                    f"{takes} footage take{'s' if takes != 1 else ''}"
                raise InputError(f"{self.output} holds {held}: a build replaces the whole "
                                 f"database and would lose them; give --force (the panel: "
                                 f"Replace Footage Takes) to replace it, or build to another file")
        return target


class ClipDatabaseBuilder:
    """Collect filmed clips, then fit the database.

    Parameters
    ----------
    template : MotionTemplate
    views : sequence of (float, float)
        (azimuth, elevation) in degrees of each ring camera, in the order of
        the clips' view axis.
    n_components, n_digits, n_sections
        See :class:`~..params.IndexParams`.
    threshold : "views", None or float
        "views" calibrates one acceptance distance per motion on the ring
        (:func:`~.matcher.view_thresholds`, the all-motion one as fallback);
        None stores none (every nearest motion is accepted); a float is stored.
    """

    def __init__(self, template, views, n_components=IndexParams.n_components,
                 n_digits=IndexParams.n_digits, n_sections=IndexParams.n_sections,
                 threshold="views"):
        self.template = template
        self.views = [(float(az), float(el)) for az, el in views]
        self.n_components = n_components
        self.n_digits = n_digits
        self.n_sections = n_sections
        self.threshold = threshold
        self.templates_ = []
        self.entries_ = []

    def add_clip(self, silhouettes, motion, action, frame_start, fps, name=None):
        """Add one clip filmed by every ring camera.

        Parameters
        ----------
        silhouettes : ndarray of uint8, shape (T, n_views, H, W)
        motion : str
            Motion id of the entries.
        action : str
            3D action capture keys for them.
        frame_start : int
            First frame of the clip (its entries span ``frame_start`` .. ``+ T - 1``).
        fps : float
        name : str, optional
            How error messages name the clip (default: ``action``).

        Returns
        -------
        int
            Entries added (views that saw the motion move).
        """
        name = action if name is None else name
        if silhouettes.ndim != 4 or silhouettes.shape[1] != len(self.views):
            raise InputError(f"action {name!r}: silhouettes of shape {silhouettes.shape}, "
                             f"expected (frames, {len(self.views)} views, height, width)")
        frame_end = frame_start + silhouettes.shape[0] - 1
        moved = 0
        for v, (az, el) in enumerate(self.views):
            try:
                self.templates_.append(self.template.transform(silhouettes[:, v]))
            except StillMotionError:
                continue  # the motion is not visible from this camera
            except InputError as exc:
                raise InputError(f"action {name!r}: {exc}") from exc
            self.entries_.append(Entry(motion, action, frame_start, frame_end, float(fps), az, el))
            moved += 1
        if moved == 0:
            raise InputError(f"action {name!r} does not move: no camera sees any motion")
        return moved

    def fit(self):
        """The database of every clip added (in memory; ``save`` writes it)."""
        db = build_database(np.stack(self.templates_), self.entries_, template=self.template,
                            n_components=self.n_components, n_digits=self.n_digits,
                            n_sections=self.n_sections)
        if self.threshold == "views":
            # Per motion, with the all-motion value as the fallback for motions seen once.
            coords = db.coordinates()
            db.threshold = view_threshold(coords, db.entries)
            db.motion_thresholds = view_thresholds(coords, db.entries)
        elif self.threshold is not None:
            db.threshold = float(self.threshold)
        return db
