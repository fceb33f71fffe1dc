"""Silhouette clips → a motion database: the numeric half of a database build.

A build films every (motion, body variant) clip with every ring camera; that
filming is Blender's (``addon/services/database_build.py``). Everything after
"the silhouettes of a clip" is here: one motion template per (clip, camera),
the entries, the eigenspace, the B-tree and the acceptance thresholds
calibrated on the ring. A camera that sees no motion (a wave seen edge-on)
contributes no entry; a clip no camera sees move is an error.
"""

import json
from dataclasses import asdict, dataclass, field

from ..errors import InputError, StillMotionError
from ..params import IndexParams, RingParams
from ..safe_write import check_output
from ..writer_lock import DEFAULT_WAIT
from .database import Entry, build_database
from .database_file import MOTION_DATABASE, footage_takes
from .matcher import view_threshold, view_thresholds
from .shards import SHARD_FILE
from .template import MotionTemplate
from .template_rows import TemplateRowsWriter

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
    shard: tuple = (0, 1)               # (I, N): film work items I mod N into a shard file

    def fingerprint(self):
        """What shards of one build must share (:mod:`.shards`): every option but where the
        output goes and how it is written."""
        keep = {k: v for k, v in asdict(self).items()
                if k not in ("output", "force", "wait", "shard")}
        return json.loads(json.dumps(keep))     # tuples as lists: as a shard file holds them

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
        index, count = self.shard
        if not (isinstance(index, int) and isinstance(count, int) and 0 <= index < count):
            raise InputError(f"shard {self.shard!r}: give (I, N) with 0 <= I < N")
        return template

    def checked_output(self, inputs=()):
        """The database file to write, refused before any filming (see
        :func:`~..safe_write.check_output`; ``inputs`` are (role, path) read by the build).

        Run again under the output's writer lock: a database that holds footage takes
        (or is too damaged to tell) is replaced only with ``force``.
        """
        if self.shard[1] > 1:
            return check_output(self.output, "the build shard", SHARD_FILE, inputs)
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
        # Rows past 32 MB wait in a temporary file (float16, as the database stores them).
        self.templates_ = TemplateRowsWriter(template.n_features)
        self.entries_ = []
        self.work_ = []

    def add_clip(self, silhouettes, motion, action, frame_start, fps, name=None, key=(0, 0),
                 view_ids=None):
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
        key : (int, int)
            (body variant, clip) numbers of this clip in the build: each entry's work item
            is ``(*key, view)`` (what a shard merge orders by).
        view_ids : sequence of int, optional
            The ring cameras ``silhouettes`` holds (a shard's share); default all. A
            shard's clip may then add nothing (the merge checks that some camera saw it).

        Returns
        -------
        int
            Entries added (views that saw the motion move).
        """
        name = action if name is None else name
        ids = list(range(len(self.views))) if view_ids is None else list(view_ids)
        if silhouettes.ndim != 4 or silhouettes.shape[1] != len(ids):
            raise InputError(f"action {name!r}: silhouettes of shape {silhouettes.shape}, "
                             f"expected (frames, {len(ids)} views, height, width)")
        frame_end = frame_start + silhouettes.shape[0] - 1
        moved = 0
        for k, v in enumerate(ids):
            az, el = self.views[v]
            try:
                self.templates_.append(self.template.transform(silhouettes[:, k]))
            except StillMotionError:
                continue  # the motion is not visible from this camera
            except InputError as exc:
                raise InputError(f"action {name!r}: {exc}") from exc
            self.entries_.append(Entry(motion, action, frame_start, frame_end, float(fps), az, el))
            self.work_.append((*key, v))
            moved += 1
        if moved == 0 and view_ids is None:
            raise InputError(f"action {name!r} does not move: no camera sees any motion")
        return moved

    def shard(self, options, index, count, clips):
        """The :class:`~.shards.Shard` of what was added (this machine's share of a build)."""
        from .shards import Shard

        return Shard(options, index, count, clips, self.work_, self.entries_,
                     self.templates_.finish())

    def fit(self):
        """The database of every clip added (in memory; ``save`` writes it)."""
        db = build_database(self.templates_.finish(), self.entries_, template=self.template,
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


def merge_shard_files(paths, output, force=False, wait=DEFAULT_WAIT, inputs=()):
    """Merge the shard files of one build into the database ``output`` (:mod:`.shards`).

    The output is refused as :meth:`BuildOptions.checked_output` refuses a build's, before
    the shards are read; its writer lock is held while it is written.

    Returns
    -------
    MotionDatabase
        The saved database, the one a one-machine build with the same options makes.
    """
    from ..writer_lock import writer_lock
    from .shards import merge_shards, read_shard

    paths = [str(p) for p in paths]
    if not paths:
        raise InputError("merge needs the shard files of a build")
    sources = [("build shard", p) for p in paths] + list(inputs)
    target = BuildOptions(output=output, force=force).checked_output(sources)
    shards = [read_shard(p) for p in paths]
    options = dict(shards[0].options)
    views = options.pop("views")
    build = BuildOptions(output=str(target), force=force, wait=wait,
                         **{k: tuple(v) if isinstance(v, list) else v for k, v in options.items()})
    builder = ClipDatabaseBuilder(build.validated(), views, build.n_components, build.n_digits,
                                  build.n_sections, build.threshold)
    db = merge_shards(shards, builder)
    with writer_lock(target, wait):
        build.checked_output(sources)     # again, under the lock
        db.save(target)
    db.path = str(target)
    return db
