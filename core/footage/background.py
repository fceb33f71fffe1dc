"""The background a person is told apart from, when nobody gave a clean plate.

Two mechanisms, both right by construction rather than tuned:

* :class:`RunningPlate`, a causal running median, started from frames spread
  over the clip and updated as the video plays, with no frame history kept;
  it never learns from the pixels where the tracked person is once they have
  been seen moving (:attr:`~.extractor.SilhouetteExtractor.hold`), so someone
  who stops, sits or lies after a fall stays in view.
* :func:`repair_plate`: a person who never leaves their place (a webcam
  view, someone waving or picking something up on one spot) *is* the median
  of the clip there. OpenCV's own people detector finds them in a few of the
  frames, GrabCut cuts them out inside its box, and the pixels where a person
  stands but the plate does not see one are filled from the background
  around them (inpainting). Where the plate already sees the person — they
  walked in, the usual case — nothing is filled, so a detector's miss or
  false box costs at most what the plain median did.
"""

import cv2
import numpy as np

from ..errors import InputError
from .extractor import MOVING_SHARE, SilhouetteExtractor, differs

__all__ = ["RunningPlate", "PersonDetector", "repair_plate", "median_plate"]

# A person fills about a third of the detector's box; a box this much covered by the
# silhouette is someone the plate already sees (the usual case: they walked in).
SEEN_SHARE = 0.25


def median_plate(frames):
    """The per-pixel median (h, w, 3) uint8 of same-sized BGR ``frames``: the background
    where a moving person covers each pixel in under half of them."""
    return np.median(np.stack(list(frames)), axis=0).astype(np.uint8)


class RunningPlate:
    """Causal running-median background (the approximate median of McFarlane & Schofield).

    Started from the exact median of look-ahead samples, the plate then moves
    each pixel one ``step`` towards every new sample: it converges to the
    median of recent frames at the cost of one comparison per pixel, with no
    frame history kept at all. A region that changes by ``d`` grey levels is
    absorbed after about ``d / step`` samples (a contrast of ~60 levels: about
    ``60 / 2 × 0.4 s ≈ 12 s``), except where the update is held.

    Parameters
    ----------
    fps : float
    sample_seconds : float, default 0.4
        Time between updates.
    step : int, default 2
        Grey levels a pixel moves per update.
    """

    def __init__(self, fps, sample_seconds=0.4, step=2):
        self.every = max(1, int(round(sample_seconds * fps)))
        self.step = int(step)
        self.plate = None

    def bootstrap(self, frames):
        """Start from the exact median of look-ahead frames (spread over the clip)."""
        frames = list(frames)
        if not frames:
            raise InputError("no frames to start the background from")
        self.plate = median_plate(frames)

    def update(self, index, frame, hold=None):
        """Move the plate towards ``frame`` at sampling instants, except where ``hold``
        (uint8 mask, plate's height and width) is set; returns the plate."""
        if index % self.every == 0:
            up = cv2.compare(frame, self.plate, cv2.CMP_GT)
            down = cv2.compare(frame, self.plate, cv2.CMP_LT)
            step = np.full_like(self.plate, self.step)
            if hold is not None:
                step[hold > 0] = 0
            plate = cv2.add(self.plate, cv2.bitwise_and(up, step))
            self.plate = cv2.subtract(plate, cv2.bitwise_and(down, step))
        return self.plate

    def reseed(self, frame):
        """Start again from ``frame``, after a change of the whole picture. A person in
        it leaves a ghost once they move; it fades as any change does, and the
        tracker follows the blob that moves."""
        self.plate = frame.copy()


class PersonDetector:
    """Upright people in a frame: OpenCV's HOG detector with its bundled linear SVM
    (Dalal & Triggs), shipped inside opencv-python-headless on every platform.

    Parameters
    ----------
    upscale : float, default 3.0
        The frame is enlarged this many times before detection: the detector's
        128-pixel window holds a person about 96 pixels tall, so people from
        about ``96 / upscale`` pixels tall up are found (32 at the default, a
        little more than the 24 the working width is raised to).
    pyramid_scale : float, default 1.1
        Ratio between the detector's pyramid levels.
    """

    def __init__(self, upscale=3.0, pyramid_scale=1.1):
        self.upscale = float(upscale)
        self.pyramid_scale = float(pyramid_scale)
        self._hog = cv2.HOGDescriptor()
        self._hog.setSVMDetector(cv2.HOGDescriptor_getDefaultPeopleDetector())

    def __call__(self, frame):
        """The most confident person's box ``(x0, y0, x1, y1)`` in ``frame``'s pixels
        (int, clipped to the frame; ``x1``, ``y1`` exclusive), or None."""
        h, w = frame.shape[:2]
        big = cv2.resize(frame, (int(round(w * self.upscale)), int(round(h * self.upscale))),
                         interpolation=cv2.INTER_LINEAR)
        rects, weights = self._hog.detectMultiScale(big, winStride=(8, 8), padding=(8, 8),
                                                    scale=self.pyramid_scale)
        if len(rects) == 0:
            return None
        x, y, bw, bh = rects[int(np.argmax(np.ravel(weights)))] / self.upscale
        return (max(0, int(x)), max(0, int(y)), min(w, int(np.ceil(x + bw))),
                min(h, int(np.ceil(y + bh))))


def repair_plate(plate, samples, detector, n=2, min_area=None):
    """``plate`` with every person it holds taken out, and the pixels filled.

    A sample's person is cut out (GrabCut inside the detector's box) where the plate
    does not already see them; the cut is kept only when something in the detector's
    box moves (pixels of the box that differ from the plate in some sample, at least
    :data:`~.extractor.MOVING_SHARE` of the box): a person who never left still
    moves an arm or turns, a false box on a cupboard does not, and filling it would
    make the cupboard a blob in every frame.

    Parameters
    ----------
    plate : ndarray of uint8, shape (h, w, 3)
        A median of ``samples``.
    samples : sequence of ndarray of uint8, shape (h, w, 3)
        Frames of the clip; ``n`` of them, spread evenly, are looked at.
    detector : callable
        Frame → person box ``(x0, y0, x1, y1)`` or None (:class:`PersonDetector`).
    n : int, default 2
        Samples looked at (a detection costs ~25 ms on a 160-pixel-wide frame).
    min_area : float, optional
        Smallest blob of the silhouettes against ``plate``
        (:class:`~.extractor.SilhouetteExtractor`'s default when None).

    Returns
    -------
    repaired : ndarray of uint8, shape (h, w, 3)
    filled : ndarray of bool, shape (h, w)
        The pixels that were filled.
    """
    samples = list(samples)
    seen = SilhouetteExtractor(plate, **({} if min_area is None else {"min_area": min_area}))
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (5, 5))
    moved = None   # worked out only for a box the plate does not see (the rare case)
    filled = np.zeros(plate.shape[:2], np.uint8)
    for sample in samples[::max(1, len(samples) // n)][:n]:
        box = detector(sample)
        if box is None or not _cuttable(box, sample.shape):
            continue
        x0, y0, x1, y1 = box
        silhouette = cv2.dilate(seen(sample), kernel)
        if (silhouette[y0:y1, x0:x1] > 0).mean() > SEEN_SHARE:
            continue   # the plate already sees them: nothing to cut out (and GrabCut is slow)
        moved = _moved_pixels(plate, samples, seen.threshold) if moved is None else moved
        if np.count_nonzero(moved[y0:y1, x0:x1]) < MOVING_SHARE * (x1 - x0) * (y1 - y0):
            continue   # nothing in the box ever moves: a cupboard, or a statue of a person
        unseen = cv2.bitwise_and(_grabcut_person(sample, box), cv2.bitwise_not(silhouette))
        filled |= cv2.dilate(cv2.morphologyEx(unseen, cv2.MORPH_OPEN, kernel), kernel)
    if not filled.any():
        return plate, filled > 0
    return cv2.inpaint(plate, filled, 3, cv2.INPAINT_TELEA), filled > 0


def _moved_pixels(plate, samples, threshold):
    """uint8 mask (0/255): pixels where some sample differs from ``plate`` by more than
    ``threshold`` (colour distance)."""
    moved = np.zeros(plate.shape[:2], bool)
    for sample in samples:
        moved |= differs(cv2.absdiff(sample, plate).astype(np.float32), threshold)
    return moved.astype(np.uint8) * 255


def _cuttable(box, shape):
    """Whether GrabCut can cut a person out of ``box``: a few pixels across, with
    background around it to learn from (a box over nearly the whole frame has none)."""
    x0, y0, x1, y1 = box
    width, height = x1 - x0, y1 - y0
    return width >= 4 and height >= 8 and width * height < 0.8 * shape[0] * shape[1]


def _grabcut_person(frame, box, iterations=3):
    """uint8 mask (0/255) of the person GrabCut finds inside ``box`` of ``frame``."""
    x0, y0, x1, y1 = box
    mask = np.zeros(frame.shape[:2], np.uint8)
    background, foreground = np.zeros((1, 65)), np.zeros((1, 65))
    # GrabCut starts its colour models with k-means on OpenCV's random generator: seeded,
    # so that the same footage gives the same silhouettes (a CLI run and the panel's).
    cv2.setRNGSeed(0)
    cv2.grabCut(frame, mask, (x0, y0, x1 - x0, y1 - y0), background, foreground, iterations,
                cv2.GC_INIT_WITH_RECT)
    person = (mask == cv2.GC_FGD) | (mask == cv2.GC_PR_FGD)
    return person.astype(np.uint8) * 255
