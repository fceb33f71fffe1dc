"""Motion templates: one image that summarises a silhouette clip (patent claim 2).

A clip of binary silhouettes ``(T, H, W)`` becomes a single float32 image:

* ``mode="difference"`` (the patent's main form): the difference images of
  frames *t* and *t + step* (pixels that did not change are removed, i.e. the
  XOR of the two masks) are overlaid;
* ``mode="overlay"`` (the Fig. 4/5 variant): the background-removed silhouettes
  themselves are overlaid;
* ``mode="both"``: the two side by side, an image of ``size × 2·size`` — how
  the figure moved and the posture it moved through. Difference images alone
  are blind to posture: a seated person waving, a walk seen end-on and a fall
  can leave similar scatters of changed pixels, while their overlaid
  silhouettes (a seated block, an upright column, a body ending on the floor)
  differ.

``weighting="recency"`` weights later frames more, as in a motion history
image, so that the template also encodes the direction of the motion.

``phases=2`` (the default) overlays the first and the second half of the clip
separately and puts the two images side by side (motion: first half, second
half; posture likewise), so the template also says *when* the figure moved
and what it looked like before and after. One overlay of a whole window
cannot: a walk that ends in a fall, and a walk across the room, leave the same
smear of changed pixels, while their halves (upright strides, then a body
going down and lying) do not (``docs/benchmarks.md``).

Every frame is first cropped to the figure's bounding box over the whole clip
(with a margin, keeping the aspect ratio) and resized to ``size × size``, so
the template does not depend on where the person stands in the frame or how
large they appear, and a difference is measured at template resolution. The
overlay is optionally edge-filtered (LoG or Sobel, claim 4), raster scanned
and scaled to unit L2 norm (eq. 1).
"""

import functools

import cv2
import numpy as np

from ..errors import InputError, StillMotionError
from ..params import TemplateParams, typed_params
from ..validation import as_silhouettes, check_positive_int

__all__ = ["MotionTemplate"]

_D = TemplateParams  # the one home of the defaults of MotionTemplate's parameters
_MODES = ("difference", "overlay", "both")
_WEIGHTINGS = ("uniform", "recency")
_FILTERS = (None, "log", "sobel")
# (parameter, test, what the message says it must be)
_RANGES = (
    ("pose_weight", lambda v: 0.0 < v < 1.0, "between 0 and 1 (exclusive)"),
    ("margin", lambda v: 0.0 <= v <= 2.0, "between 0 and 2"),
    ("filter_sigma", lambda v: v > 0.0, "> 0"),
    ("min_motion", lambda v: 0.0 <= v < 1.0, "in [0, 1)"),
    ("change_threshold", lambda v: 0.0 <= v < 1.0, "in [0, 1)"),
    ("smoothing", lambda v: 0.0 <= v <= 8.0, "between 0 and 8 pixels"),
)


@functools.lru_cache(maxsize=64)
def _area_matrix(n_in, n_out):
    """(n_out, n_in) float32 weights of area-averaging resampling (rows sum to 1)."""
    edges = np.linspace(0.0, n_in, n_out + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    pix = np.arange(n_in)[None, :]
    overlap = np.clip(np.minimum(hi, pix + 1) - np.maximum(lo, pix), 0.0, None)
    return (overlap / (hi - lo)).astype(np.float32)


@functools.lru_cache(maxsize=16)
def _gauss_taps(n, sigma):
    """The smoothing of difference images: ``(taps, renorm)``.

    ``taps`` (2r + 1,) float32 are a Gaussian of ``sigma`` pixels cut where it falls
    under 1e-4 of its peak; ``renorm`` (n, n) float32 is the reciprocal of the taps'
    zero-bordered response to an image of ones. Filtered with zero borders and
    multiplied by ``renorm``, an n×n image is smoothed as the separable matrix
    ``B · X · Bᵀ`` would, whose rows hold the taps renormalised to sum to 1 where
    they reach past a border (a limb at the edge of the crop keeps its weight).
    """
    offsets = np.arange(-(n - 1), n)
    g = np.exp(-0.5 * (offsets / sigma) ** 2)
    g[g < 1e-4] = 0.0
    r = int(np.abs(offsets[g > 0]).max())
    taps = g[n - 1 - r:n + r].astype(np.float32)
    ones = cv2.sepFilter2D(np.ones((n, n), np.float32), -1, taps, taps,
                           borderType=cv2.BORDER_CONSTANT)
    return taps, (1.0 / ones).astype(np.float32)


class MotionTemplate:
    """Compress a silhouette sequence into one motion template.

    Parameters
    ----------
    size : int, default 48
        Side of the square template image in pixels. Chosen by
        ``bench/template.py``: top-1 accuracy on held-out views peaks at 32–48
        and falls from 64 up to the patent's 256, which resolve outline detail
        that differs between views and bodies; at 32 some small motions seen
        edge-on no longer register, at 48 every ring view does.
    step : int, default 2
        Frame offset of the difference images: frame *t* against *t + step*.
        At 24–30 fps a single frame moves a walking body seen from the front
        by less than outline noise; every second frame registers it.
    mode : {"difference", "overlay", "both"}, default "both"
        Overlay difference images (claim 2), the silhouettes themselves, or
        both side by side (the default: see the module docstring).
    pose_weight : float, default 0.3
        With ``mode="both"``, the share of the template's energy given to the
        silhouette overlay (the motion block and the posture block are each
        normalised, then weighted by ``sqrt(1 - pose_weight)`` and
        ``sqrt(pose_weight)``): motion stays the main cue, posture breaks its
        ties: a travelling walk and a fall leave similar smears of motion;
        where the body ends up (upright, or on the floor) tells them apart.
        How the value was chosen is in ``docs/benchmarks.md``.
    phases : int, default 2
        Consecutive parts of the clip overlaid separately and placed side by
        side, each weighted by recency within its part (see the module
        docstring). 1 is the patent's single overlay (and what a database
        saved without this parameter used).
    weighting : {"uniform", "recency"}, default "recency"
        Weights rising linearly with time (motion history), or equal weights.
        A uniform overlay of differences is the same forwards and backwards,
        so it cannot tell sitting down from standing up, or falling from
        getting up; recency weighting can, at no cost in accuracy on
        ``bench/template.py``.
    margin : float, default 0.1
        Border added around the figure's bounding box, as a fraction of its
        longer side.
    filter : {None, "log", "sobel"}, default None
        Edge filter applied to the resized template (claim 4).
    filter_sigma : float, default 1.0
        Gaussian sigma in template pixels for the LoG filter.
    min_motion : float, default 0.003
        A clip whose changed occupancy per difference image (measured on
        frames averaged over three time steps) is under this fraction of the
        mean figure area is "still" and has no template. Outline jitter of a
        person standing still measures 0; a body sitting down seen from the
        front, the slowest library motion, about 0.008.
    change_threshold : float, default 0.12
        Differences are taken between frames already resized to the template
        size (pixel values are occupancies in [0, 1]) and smoothed; a change
        smaller than this is "unchanged" and removed. Together with
        ``smoothing`` it suppresses the pixel-level jitter of real silhouette
        outlines while keeping moving limbs.
    smoothing : float, default 0.8
        Gaussian sigma, in template pixels, applied to each difference image
        before ``change_threshold``; 0 disables it. The defaults of both were
        chosen with ``bench/template.py`` and the outline-jitter test.
    """

    def __init__(self, size=_D.size, step=_D.step, mode=_D.mode, pose_weight=_D.pose_weight,
                 phases=_D.phases, weighting=_D.weighting, margin=_D.margin, filter=_D.filter,
                 filter_sigma=_D.filter_sigma, min_motion=_D.min_motion,
                 change_threshold=_D.change_threshold, smoothing=_D.smoothing):
        self.size = size
        self.step = step
        self.mode = mode
        self.pose_weight = pose_weight
        self.phases = phases
        self.weighting = weighting
        self.margin = margin
        self.filter = filter
        self.filter_sigma = filter_sigma
        self.min_motion = min_motion
        self.change_threshold = change_threshold
        self.smoothing = smoothing
        self._validate_params()

    # -- parameters ---------------------------------------------------------
    def _validate_params(self):
        check_positive_int(self.size, "size", minimum=4)
        check_positive_int(self.step, "step")
        check_positive_int(self.phases, "phases")
        if self.phases > 8:
            raise InputError(f"phases must be at most 8, got {self.phases}")
        for name, allowed in (("mode", _MODES), ("weighting", _WEIGHTINGS), ("filter", _FILTERS)):
            if getattr(self, name) not in allowed:
                raise InputError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        for name, ok, says in _RANGES:
            if not ok(float(getattr(self, name))):
                raise InputError(f"{name} must be {says}, got {getattr(self, name)}")

    def get_params(self):
        """Return the constructor parameters as a JSON-friendly dict."""
        return typed_params(TemplateParams, self)

    @property
    def shape(self):
        """Shape of the template image: ``(size, phases * size)``, twice as wide for "both"."""
        blocks = 2 * self.phases if self.mode == "both" else self.phases
        return (self.size, blocks * self.size)

    @property
    def n_features(self):
        """Length of a template vector: ``size * size`` per phase and block (``both``: two blocks)."""
        return self.shape[0] * self.shape[1]

    @property
    def min_frames(self):
        """Shortest clip that has a template: ``step + 1`` frames for differences."""
        return 2 if self.mode == "overlay" else self.step + 1

    # -- computation --------------------------------------------------------
    def image(self, silhouettes):
        """Motion template as an image.

        Parameters
        ----------
        silhouettes : array-like of bool or uint8, shape (T, H, W)
            Foreground masks; any non-zero pixel is the figure.

        Returns
        -------
        ndarray of float32, shape :attr:`shape`
            Unit L2 norm.

        Raises
        ------
        InputError
            Wrong shape/dtype, too few frames, or no foreground at all.
        StillMotionError
            The figure does not move.
        """
        sils = as_silhouettes(silhouettes, min_frames=self.min_frames)
        img = self._image_unchecked(sils)
        if img is None:
            if not sils.any():
                raise InputError("silhouettes contain no foreground pixels (nobody in view)")
            raise StillMotionError(
                f"no motion in {sils.shape[0]} frames: fewer changed pixels than "
                f"min_motion={self.min_motion} of the figure area")
        return img

    def transform(self, silhouettes):
        """Raster-scanned motion template, shape (n_features,), float32, unit norm.

        See :meth:`image` for parameters and errors.
        """
        return self.image(silhouettes).reshape(-1)

    def _image_unchecked(self, sils):
        """Template of a validated (T, H, W) bool clip, or None if it is still."""
        frames = self._cropped_frames(sils)
        if frames is None:
            return None
        if self._is_still(frames):
            return None
        if self.mode == "difference":
            return self._phased(frames, motion=True)
        if self.mode == "overlay":
            return self._phased(frames, motion=False)
        motion, pose = self._phased(frames, motion=True), self._phased(frames, motion=False)
        if motion is None or pose is None:
            return None
        w = float(self.pose_weight)
        return np.concatenate([np.float32(np.sqrt(1.0 - w)) * motion,
                               np.float32(np.sqrt(w)) * pose], axis=1)

    def _phased(self, frames, motion):
        """The phases' overlays side by side, (S, phases·S), unit norm; None if empty.

        Phase *p* holds frames ``[a, b)`` of the clip, and for motion the
        differences whose later frame is in ``[a, b)``, so the phases split
        the differences without overlap or gaps.
        """
        n = frames.shape[0]
        bounds = [round(i * n / self.phases) for i in range(self.phases + 1)]
        # Difference j compares frames j and j + step: it belongs to the phase of j + step.
        layers, shift = (self._changes(frames), self.step) if motion else (frames, 0)
        images = [self._overlay(layers[max(0, a - shift):max(0, b - shift)])
                  for a, b in zip(bounds[:-1], bounds[1:])]
        img = np.concatenate(images, axis=1)
        norm = float(np.linalg.norm(img))
        if not norm > 0.0:
            return None
        return (img / norm).astype(np.float32)

    def _overlay(self, layers):
        """Weighted sum of (n, S, S) layers, filtered (not normalised); zeros if n = 0."""
        n = layers.shape[0]
        if n == 0:
            return np.zeros((self.size, self.size), dtype=np.float32)
        if self.weighting == "recency":
            weights = np.arange(1, n + 1, dtype=np.float32) / n
        else:
            weights = np.ones(n, dtype=np.float32)
        return self._filtered(np.tensordot(weights, layers, axes=1).astype(np.float32))

    def _changes(self, frames):
        """Difference images with the unchanged parts removed, (T - step, S, S).

        Measured on occupancy at template resolution and smoothed, so a
        one-pixel wobble of the outline at camera resolution stays under
        change_threshold while a moving limb does not.
        """
        if not self.smoothing > 0:
            diffs = np.abs(frames[self.step:] - frames[:-self.step])
        else:
            n, size = frames.shape[0] - self.step, self.size
            taps, renorm = _gauss_taps(size, float(self.smoothing))
            pad = taps.size // 2
            # The differences stacked one above the other with `pad` zero rows between
            # them: one zero-bordered filtering of the stack (in C, 0.6x the time of a
            # matrix product per image) smooths each as if it were alone.
            stack = np.zeros((n, size + pad, size), np.float32)
            np.subtract(frames[self.step:], frames[:-self.step], out=stack[:, :size])
            np.abs(stack, out=stack)
            smoothed = cv2.sepFilter2D(stack.reshape(-1, size), -1, taps, taps,
                                       borderType=cv2.BORDER_CONSTANT)
            diffs = smoothed.reshape(n, size + pad, size)[:, :size] * renorm
        # Zero under change_threshold: values over the float32 just below it are kept.
        below = float(np.nextafter(np.float32(self.change_threshold), np.float32(-np.inf)))
        flat = diffs.reshape(-1, diffs.shape[-1])
        cv2.threshold(flat, below, 0.0, cv2.THRESH_TOZERO, dst=flat)
        return diffs

    def _is_still(self, frames):
        """True when changed occupancy per difference is under min_motion of the figure.

        Judged on frames averaged over three time steps: outline noise changes
        at random from frame to frame and averages out, real motion does not.
        """
        if frames.shape[0] >= self.step + 3:
            frames = (frames[:-2] + frames[1:-1] + frames[2:]) / np.float32(3.0)
        diffs = self._changes(frames)
        changed = float(diffs.sum())
        mean_area = float(frames.sum()) / frames.shape[0]
        return changed == 0.0 or changed / diffs.shape[0] < self.min_motion * mean_area

    def _cropped_frames(self, sils):
        """Crop every frame to the clip's square bounding box and resize to S×S.

        Returns float32 occupancy in [0, 1] of shape (T, size, size), or None
        when there is no foreground at all.
        """
        union = sils.any(axis=0)
        rows = np.flatnonzero(union.any(axis=1))
        if rows.size == 0:
            return None
        cols = np.flatnonzero(union.any(axis=0))
        r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
        h, w = r1 - r0, c1 - c0
        side = max(int(round(max(h, w) * (1.0 + 2.0 * float(self.margin)))), h, w)
        top, left = (side - h) // 2, (side - w) // 2
        area = _area_matrix(side, self.size)
        # Area-average resampling of all frames at once, A · frame · Aᵀ, restricted to
        # the columns of A that the crop covers (the padding around it is zero).
        rows = area[:, top:top + h]
        cols = area[:, left:left + w]
        return rows @ sils[:, r0:r1, c0:c1].astype(np.float32) @ cols.T

    def _filtered(self, img):
        if self.filter == "log":
            blurred = cv2.GaussianBlur(img, (0, 0), float(self.filter_sigma))
            return cv2.Laplacian(blurred, cv2.CV_32F, ksize=3)
        if self.filter == "sobel":
            gx = cv2.Sobel(img, cv2.CV_32F, 1, 0, ksize=3)
            gy = cv2.Sobel(img, cv2.CV_32F, 0, 1, ksize=3)
            return cv2.magnitude(gx, gy)
        return img

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"MotionTemplate({args})"
