"""Footage → person silhouettes: one static, uncalibrated camera, no markers.

The background is a *running median plate* (see :class:`RunningPlate`),
started from the median of the first seconds of the clip and updated as the
video plays, with no frame history kept, so memory does not grow with the
video's length. A person who moves never settles into it; one who lies still
after a fall stays visible for several seconds before fading into it. A clean
background image given by the user replaces it. Each frame is first corrected
by a per-channel gain fitted on the background (exposure and white balance
that drift), then compared with the plate in a way that ignores shadows and
lighting changes (darker or brighter, same chromaticity), and cleaned with
morphology. A frame in which most of the picture changed is a lighting or
camera event, never a person: it has no silhouette and the background starts
again from it. The person is the largest blob, tracked from frame to frame
(near where they were, and of several blobs the one that moves) so that a
chair moved in a corner, or the ghost of where someone stood, does not take
over.
"""

import itertools
import math

import cv2
import numpy as np

from ..errors import InputError
from .video import iter_frames, open_footage, sample_frames

__all__ = ["RunningPlate", "SilhouetteExtractor", "silhouettes"]


def _work(frame, width):
    h, w = frame.shape[:2]
    if w == width:
        return frame
    return cv2.resize(frame, (width, int(round(h * width / w))), interpolation=cv2.INTER_AREA)


class RunningPlate:
    """Causal running-median background (the approximate median of McFarlane & Schofield).

    Started from the exact median of look-ahead samples, the plate then moves
    each pixel one ``step`` towards every new sample: it converges to the
    median of recent frames at the cost of one comparison per pixel, with no
    frame history kept at all. A region that changes by ``d`` grey levels is
    absorbed after about ``d / step`` samples — for a person lying still
    (a contrast of ~60 levels) about ``60 / 2 × 0.4 s ≈ 12 s``.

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
        """Start from the exact median of look-ahead frames (the first seconds)."""
        frames = list(frames)
        if not frames:
            raise InputError("no frames to start the background from")
        self.plate = np.median(np.stack(frames), axis=0).astype(np.uint8)

    def update(self, index, frame):
        """Move the plate towards ``frame`` at sampling instants; returns the plate."""
        if index % self.every == 0:
            up = cv2.compare(frame, self.plate, cv2.CMP_GT)
            down = cv2.compare(frame, self.plate, cv2.CMP_LT)
            plate = cv2.add(self.plate, cv2.bitwise_and(up, self.step))
            self.plate = cv2.subtract(plate, cv2.bitwise_and(down, self.step))
        return self.plate

    def reseed(self, frame):
        """Start again from ``frame``, after a change of the whole picture. A person in
        it leaves a ghost once they move; it fades as any change does, and the
        tracker follows the blob that moves."""
        self.plate = frame.copy()


GAIN_EVERY = 10  # frames between two fits of the exposure gain (0.4 s at 25 fps)
MIN_AREA = 0.002  # the smallest blob that can be a person, as a share of a 160-pixel-wide frame
PERSON_PIXELS = 24  # the person's height worked at, at least: half the template's (see silhouettes)
CACHE_BYTES = 64 * 2 ** 20  # working frames kept between the two passes (~45 s at 160x120)


def _first_pass(path, start, end, width, every, cache_bytes):
    """Plate samples (every ``every``-th working frame) and, while they fit in
    ``cache_bytes``, all working frames, so that a short clip is decoded once."""
    samples, cache, size = [], [], 0
    for i, frame in iter_frames(path, start, end):
        small = _work(frame, width)
        if (i - start) % every == 0:
            samples.append(small)
        if cache is not None:
            size += small.nbytes
            if size > cache_bytes:
                cache = None  # a long clip: decode it again rather than hold it
            else:
                cache.append((i, small))
    return samples, cache


def silhouettes(path, start=0, end=None, width=160, plate=None, bootstrap="clip",
                bootstrap_seconds=4.0, bootstrap_samples=48, cache_bytes=CACHE_BYTES,
                person_pixels=PERSON_PIXELS):
    """Stream (index, silhouette uint8) over a clip with a running plate.

    Parameters
    ----------
    path : str
        Video or image folder.
    start, end : int
        0-based frame range, ``end`` inclusive.
    width : int
        Working width in pixels (frames are downscaled, aspect kept); with the
        "clip" start, raised (up to the footage's own width) until the person
        is ``person_pixels`` tall.
    plate : ndarray, optional
        Clean background image (any size); replaces the running median.
    bootstrap : {"clip", "head"}, default "clip"
        Where the running median starts from: the median of
        ``bootstrap_samples`` frames spread over the whole range (a first
        pass; a person who sits still at the start but moves later is not
        baked into the background), or of the first ``bootstrap_seconds``
        only (one pass, for live or very long footage).
    bootstrap_seconds : float
        Look-ahead of the "head" start.
    bootstrap_samples : int
        Frames kept for the "clip" start.
    cache_bytes : int
        The "clip" start keeps the working frames of its first pass up to this
        many bytes (64 MiB: about 45 s at 160×120), so a clip that fits is
        decoded once; a longer one is decoded twice. Memory is bounded either way.
    person_pixels : int, default 24
        Height in working pixels the person should have at least, measured on
        the first pass's samples (the median of their silhouettes' heights): a
        person far away in high-resolution footage is worked at more pixels,
        not shrunk to a few. A figure under half the template's 48 pixels
        loses detail the template could hold.
    """
    info = open_footage(path)
    if plate is not None:
        yield from _against_plate(path, start, end, np.asarray(plate, dtype=np.uint8), width,
                                  person_pixels, info)
        return
    if bootstrap not in ("clip", "head"):
        raise InputError(f"bootstrap must be 'clip' or 'head', got {bootstrap!r}")
    running = RunningPlate(info.fps)
    cache, min_area = None, MIN_AREA
    if bootstrap == "clip":
        last = info.frame_count - 1 if end is None else min(end, info.frame_count - 1)
        every = max(1, (last - start + 1) // max(1, int(bootstrap_samples)))
        boot_end = start - 1  # the running update starts at once
        samples, cache = _first_pass(path, start, end, width, every, cache_bytes)
        running.bootstrap(samples)
        wider = _working_width(path, start, last, samples, running.plate, width, person_pixels,
                               (info.width, info.height))
        if wider > width:  # a small person: decode again at the width that shows them
            min_area = MIN_AREA * (width / wider) ** 2  # the same smallest blob, in pixels
            width = wider
            samples, cache = _first_pass(path, start, end, width, every, cache_bytes)
            running.bootstrap(samples)
    else:
        boot_end = start + int(bootstrap_seconds * info.fps)
        if end is not None:
            boot_end = min(boot_end, end)
        running.bootstrap([_work(f, width) for _, f in iter_frames(path, start, boot_end,
                                                                   running.every)])
    frames = cache if cache is not None else \
        ((i, _work(f, width)) for i, f in iter_frames(path, start, end))
    ex = SilhouetteExtractor(running.plate, min_area=min_area)
    for i, small in frames:
        if i > boot_end:
            ex.set_plate(running.update(i - start, small))
        mask = ex(small)
        if ex.event:  # the whole picture changed: start the background again from it
            running.reseed(small)
            ex.set_plate(running.plate)
        yield i, mask


def _against_plate(path, start, end, plate, width, person_pixels, info, lead_seconds=2.0):
    """Silhouettes against a clean plate, at the working width the person's size asks for.

    The person is measured on the first ``lead_seconds`` of frames, kept at up to four
    times ``width`` and then worked like the rest, so that footage is decoded once; only
    when nobody shows in them is the width measured on a dozen frames read by seeking.
    """
    frames = iter_frames(path, start, end)
    wider = width
    lead = []
    if info.width > width:
        probe = min(info.width, 4 * width)
        for i, frame in frames:
            lead.append((i, _work(frame, probe)))
            if len(lead) >= max(2, int(lead_seconds * info.fps)):
                break
        height = _probe_height([f for _, f in lead], _work(plate, probe), width) if lead else 0.0
        if height == 0.0:   # nobody in the first seconds: look over the whole range
            last = info.frame_count - 1 if end is None else min(end, info.frame_count - 1)
            wider = _working_width(path, start, last, [], None, width, person_pixels,
                                   (info.width, info.height), clean_plate=plate)
        else:
            wider = _width_for(height, width, person_pixels, (info.width, info.height))
    ex = SilhouetteExtractor(_work(plate, wider), min_area=MIN_AREA * (width / wider) ** 2)
    for i, frame in itertools.chain(lead, frames):
        yield i, ex(frame)


def _person_height(samples, plate=None, min_area=MIN_AREA, n=12):
    """Median height (pixels) of the person's silhouette in ``n`` of ``samples`` against
    ``plate`` (default: their median), or 0 when none shows one."""
    if plate is None:
        plate = np.median(np.stack(samples), axis=0).astype(np.uint8)
    extract = SilhouetteExtractor(plate, min_area=min_area)
    heights = []
    for sample in samples[::max(1, len(samples) // n)][:n]:
        rows = np.flatnonzero(extract(sample).any(axis=1))
        if rows.size:
            heights.append(rows[-1] - rows[0] + 1)
    return float(np.median(heights)) if heights else 0.0


def _working_width(path, start, end, samples, plate, width, person_pixels, native_size,
                   clean_plate=None):
    """The working width at which the person is ``person_pixels`` tall (at least
    ``width``, at most ``native``). Measured on ``samples`` at ``width`` against
    ``plate`` (their running background); when there are none, or the person is too
    small to be found in them, on a dozen frames read by seeking at up to four times
    it, against ``clean_plate`` (the user's, any size) or the frames' median. A raised
    width is rounded up to the footage's size over a whole number where one is near
    (:func:`_whole_factor_width`)."""
    native = native_size[0]
    if native <= width:
        return width
    height = _person_height(samples, plate) if samples else 0.0
    if height == 0.0:
        probe = min(native, 4 * width)
        frames = [_work(f, probe) for f in sample_frames(path, start, end, 12)]
        against = None if clean_plate is None else _work(clean_plate, probe)
        height = _probe_height(frames, against, width) if len(frames) > 1 else 0.0
        if height == 0.0:
            return width
    return _width_for(height, width, person_pixels, native_size)


def _probe_height(frames, plate, width):
    """The person's height in pixels at ``width``, measured on ``frames`` (and ``plate``,
    or their median) at a larger probe resolution; 0 when nobody shows."""
    probe = frames[0].shape[1]
    # The smallest blob keeps its size in pixels at the probe's resolution.
    return _person_height(frames, plate, MIN_AREA * (width / probe) ** 2) * width / probe


def _width_for(height, width, person_pixels, native_size):
    """The working width at which a person ``height`` pixels tall at ``width`` is
    ``person_pixels`` tall: ``width`` if they already are, at most the footage's own,
    rounded to a whole factor of it (:func:`_whole_factor_width`)."""
    if height >= person_pixels:
        return width
    return _whole_factor_width(int(min(native_size[0], round(width * person_pixels / height))),
                               *native_size)


def _whole_factor_width(wanted, native_width, native_height):
    """``wanted``, or the smallest width up to 1.5× it that divides the footage by a
    whole number in both directions: area resampling by a whole factor takes a third
    of the time of any other factor (0.8 against 2.4 ms a 1280×720 frame), more than
    decoding the frame."""
    common = math.gcd(int(native_width), int(native_height))
    fits = [native_width // k for k in range(1, common + 1)
            if common % k == 0 and wanted <= native_width // k <= 1.5 * wanted]
    return min(fits) if fits else wanted


class SilhouetteExtractor:
    """Background subtraction with shadow suppression, morphology and blob tracking.

    Parameters
    ----------
    plate : ndarray of uint8, shape (h, w, 3)
        Background at the working resolution.
    threshold : float, default 28
        Colour distance (0–441) above which a pixel differs from the plate.
    shadow_ratio : (float, float), default (0.45, 1.8)
        A pixel whose brightness is this many times the plate's, with the same
        chromaticity, is a shadow or a lighting change (camera exposure
        adapting when someone walks in), not the person.
    chroma_tolerance : float, default 0.035
        Largest chromaticity difference still counted as shadow.
    min_area : float, default 0.002
        Smallest blob, as a fraction of the frame, that can be a person.
    event_fraction : float, default 0.5
        A frame in which more than this share of the pixels differs from the
        plate is a lighting or camera event (a lamp switched, the camera
        bumped, someone next to the lens), not a person: its silhouette is
        empty and :attr:`event` is set, so that the caller can re-seed the
        background. No person seen by a fixed camera covers half its view.
    compensate_gain : bool, default True
        Divide out a per-channel gain fitted on the background before
        differencing: exposure and white balance that drift over a clip move
        every background pixel by the same factor, a person does not.

    Attributes
    ----------
    event : bool
        Whether the last frame was a lighting or camera event.
    """

    def __init__(self, plate, threshold=28.0, shadow_ratio=(0.45, 1.8), chroma_tolerance=0.035,
                 min_area=MIN_AREA, event_fraction=0.5, compensate_gain=True):
        plate = np.asarray(plate)
        if plate.ndim != 3 or plate.shape[2] != 3 or plate.dtype != np.uint8:
            raise InputError(f"plate must be a uint8 BGR image, got shape {plate.shape} {plate.dtype}")
        self.threshold = threshold
        self.shadow_ratio = shadow_ratio
        self.chroma_tolerance = chroma_tolerance
        self.min_area = min_area
        self.event_fraction = event_fraction
        self.compensate_gain = compensate_gain
        self.event = False
        self._mask = None  # the last silhouette, kept out of the gain fit
        self._g = None     # the gain in use, whether it moves any pixel, and frames seen
        self._apply_gain = False
        self._frames = 0
        self._previous = None  # the last frame, to tell the blob that moves
        self.plate = None
        self.set_plate(plate)
        self._kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
        self._close = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
        self._last = None

    def set_plate(self, plate):
        """Use another background image (same shape)."""
        if plate is self.plate:
            return
        self.plate = plate
        p = plate.astype(np.float32)
        self._plate_f = p
        self._plate_sum = (cv2.transform(p, np.ones((1, 3), np.float32)) + 1.0).reshape(-1)
        self._plate_chroma = p.reshape(-1, 3) / self._plate_sum[:, None]

    def __call__(self, frame):
        """Silhouette (uint8 0/255, plate shape) of the person in one BGR frame."""
        small = _work(frame, self.plate.shape[1])
        if small.shape != self.plate.shape:
            raise InputError(f"frame of shape {frame.shape} does not match the plate")
        f = small.astype(np.float32)
        if self.compensate_gain:
            # Refitted every few frames: exposure drifts over seconds, not frames.
            if self._frames % GAIN_EVERY == 0 or self._g is None:
                self._g = self._gain(f)
                # Within 0.5 % (about a grey level) the gain is left out.
                self._apply_gain = bool(np.abs(self._g - 1.0).max() > 0.005)
            self._frames += 1
            if self._apply_gain:
                f *= self._g
        d = f - self._plate_f
        fg = cv2.transform(d * d, np.ones((1, 3), np.float32)) > self.threshold ** 2
        # The shadow test only where the colour changed: a few percent of the frame.
        changed = np.flatnonzero(fg)
        px = f.reshape(-1, 3)[changed]
        s = px.sum(axis=1) + 1.0
        ratio = s / self._plate_sum[changed]
        chroma = np.abs(px / s[:, None] - self._plate_chroma[changed]).sum(axis=1)
        shadow = (ratio > self.shadow_ratio[0]) & (ratio < self.shadow_ratio[1]) & \
            (chroma < self.chroma_tolerance)
        mask = np.zeros(fg.size, np.uint8)
        person = changed[~shadow]
        mask[person] = 255
        mask = mask.reshape(fg.shape)
        self.event = person.size > self.event_fraction * fg.size
        if self.event:  # not a person: nothing to match, nothing to track
            self._last, self._previous, self._mask, self._g = None, small, None, None
            return np.zeros_like(mask)
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, self._kernel)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, self._close)
        previous, self._previous = self._previous, small
        return self._person(mask, small, previous)

    def _person(self, mask, frame, previous):
        n, labels, stats, centres = cv2.connectedComponentsWithStats(mask, connectivity=8)
        areas = stats[1:, cv2.CC_STAT_AREA].astype(np.float64)
        blobs = np.flatnonzero(areas >= self.min_area * mask.size)
        if not blobs.size:
            self._last = self._mask = None
            return np.zeros_like(mask)
        score = areas[blobs]
        if self._last is not None:
            # Big and near where the person was: area discounted by distance moved.
            diag = float(np.hypot(*mask.shape))
            moved = np.linalg.norm(centres[blobs + 1] - self._last, axis=1)
            score = score / (1.0 + 4.0 * moved / diag)
        if blobs.size > 1 and previous is not None:
            # Of several blobs, the one that is moving now is the person: a ghost left
            # where they stood, or a chair they moved, does not change between frames.
            change = cv2.cvtColor(cv2.absdiff(frame, previous), cv2.COLOR_BGR2GRAY)
            now = change > self.threshold / 2
            counts = np.bincount(labels[now], minlength=n)[blobs + 1]
            score = score * (1.0 + 4.0 * counts / areas[blobs])
        best = int(blobs[np.argmax(score)]) + 1  # the first of equals, as max() picked
        self._last = centres[best]
        out = (labels == best).astype(np.uint8) * 255
        # Fill interior holes (a shirt the colour of the wall behind it).
        filled = out.copy()
        cv2.floodFill(filled, None, (0, 0), 255)
        self._mask = out | (255 - filled)
        return self._mask

    def _gain(self, f):
        """Per-channel factor (3,) that takes ``f``'s background to the plate's.

        Fitted as the median ratio over a grid of pixels away from the last
        silhouette, so the person does not pull it; 1 where too few are left.
        """
        grid = (slice(None, None, 4), slice(None, None, 4))
        away = np.ones(f.shape[:2], bool) if self._mask is None else \
            cv2.dilate(self._mask, self._close) == 0
        away = away[grid] & (self._plate_f[grid].min(axis=2) > 16)  # not black: a ratio
        if np.count_nonzero(away) < 0.2 * away.size:
            return np.ones(3, np.float32)
        ratio = (self._plate_f[grid][away] + 1.0) / (f[grid][away] + 1.0)
        return np.median(ratio, axis=0).astype(np.float32)
