"""Footage → person silhouettes: one static, uncalibrated camera, no markers.

The background is the median of frames spread over the clip, kept until the
whole picture changes (a lamp, a bumped camera), from where a *running median*
(:class:`~.background.RunningPlate`) takes over; for live or very long footage
the running median starts from the first seconds. No frame history is kept, so
memory does not grow with the video's length. A person who moves never
settles into it, and once seen moving is not absorbed while they stop, sit or
lie after a fall (the running update is held under them). A person who never
leaves their place is in that median: the people detector finds them and the
plate is repaired (:func:`~.background.repair_plate`). A clean background image
given by the user replaces all of this. Each frame is compared with the plate
by :class:`~.extractor.SilhouetteExtractor` (exposure drift, shadows, lighting
events, blob tracking). The working resolution is chosen from the person's
size in pixels, not fixed.
"""

import math

import numpy as np

from ..errors import InputError
from .background import PersonDetector, RunningPlate, median_plate, repair_plate
from .extractor import MIN_AREA, SilhouetteExtractor
from .video import iter_frames, open_footage, sample_frames, to_width

__all__ = ["RunningPlate", "SilhouetteExtractor", "silhouettes"]

PERSON_PIXELS = 24  # the person's height worked at, at least: half the template's (see silhouettes)
PROBE_FRAMES = 12  # frames the person's height is measured on (their median)
PROBE_SCALE = 4  # a small person is measured at up to this many times the working width
CACHE_BYTES = 64 * 2 ** 20  # working frames kept between the two passes (~45 s at 160x120)


def _probe_width(native, width):
    """The width a small person is measured at: up to :data:`PROBE_SCALE` times the
    working ``width``, at most the footage's own ``native`` width."""
    return min(native, PROBE_SCALE * width)


def _first_pass(path, start, end, width, every, cache_bytes, probe=None):
    """Plate samples (every ``every``-th working frame), the same frames at the ``probe``
    width (none without one) and, while they fit in ``cache_bytes``, all working frames,
    so that a short clip is decoded once."""
    samples, probes, cache, size = [], [], [], 0
    # Shrunk here, not on the decoding thread: this pass keeps its thread idle, and
    # decoding is what it waits on (no-plate 1280x720 capture 170 -> 150 frames a second
    # with the shrinking moved there); the probe's copies of the samples cost no time then.
    for i, frame in iter_frames(path, start, end):
        small = to_width(frame, width)
        if (i - start) % every == 0:
            samples.append(small)
            if probe is not None:
                probes.append(to_width(frame, probe))
        if cache is not None:
            size += small.nbytes
            if size > cache_bytes:
                cache = None  # a long clip: decode it again rather than hold it
            else:
                cache.append((i, small))
    return samples, probes, cache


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
        The background: the median of ``bootstrap_samples`` frames spread
        over the whole range (a first pass; a person who sits still at the
        start but moves later is not baked into it), kept as it is until the
        whole picture changes — then it runs on from that frame — so a person
        who sits or lies still is never learnt away; or a running median
        started from the first ``bootstrap_seconds`` (one pass, for live or
        very long footage), held under a person who keeps still. Either is
        repaired where a person never left (:func:`~.background.repair_plate`).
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
    running, detector = RunningPlate(info.fps), PersonDetector()
    cache, min_area = None, MIN_AREA
    if bootstrap == "clip":
        boot_end = start - 1  # the running update starts at once
        width, min_area, cache = _clip_start(path, start, end, width, info, running, detector,
                                             bootstrap_samples, cache_bytes, person_pixels)
    else:
        boot_end = start + int(bootstrap_seconds * info.fps)
        if end is not None:
            boot_end = min(boot_end, end)
        samples = [to_width(f, width) for _, f in iter_frames(path, start, boot_end,
                                                              running.every)]
        running.bootstrap(samples)
        running.plate, _ = repair_plate(running.plate, samples, detector)
    # Not cached: decoded again, shrunk on the decoding thread while this one works.
    frames = cache if cache is not None else iter_frames(path, start, end, width=width)
    ex = SilhouetteExtractor(running.plate, min_area=min_area)
    # The median of the whole clip is its background: nothing in it is learnt away (a
    # person who sits or lies still stays in view) until the picture changes as a whole.
    learning = ex.track_hold = bootstrap == "head"
    for i, small in frames:
        mask = ex(small)
        if ex.event:  # the whole picture changed: start the background again from it
            running.reseed(small)   # (one frame: nothing in it has moved, nothing to repair)
            ex.set_plate(running.plate)
            learning = ex.track_hold = True
        elif learning and i > boot_end:  # for the next frame, from this one as the plate sees it
            ex.set_plate(running.update(i - start, ex.corrected, ex.hold))
        yield i, mask


def _clip_start(path, start, end, width, info, running, detector, n_samples, cache_bytes,
                person_pixels):
    """Start ``running`` from ``n_samples`` frames spread over the range, repaired where
    a person never left (:func:`~.background.repair_plate`), at the working width the
    person's size asks for. Returns (width, smallest blob share, cached frames or None).

    The samples are also kept at the probe's width (up to four times ``width``: 33 MB
    for 48 samples of 640x360), so that where the person is small the plate is made
    wider from them and the clip is decoded once more, while it is worked, rather than
    twice more (once for the samples, once to work it): no-plate capture of a small
    person in 1280x720 footage ran at 0.22-0.30 of the decode-only rate."""
    last = info.frame_count - 1 if end is None else min(end, info.frame_count - 1)
    every = max(1, (last - start + 1) // max(1, int(n_samples)))
    probe = _probe_width(info.width, width) if info.width > width else None
    samples, probes, cache = _first_pass(path, start, end, width, every, cache_bytes, probe)
    running.bootstrap(samples)
    running.plate, _ = repair_plate(running.plate, samples, detector)
    wider = _working_width(path, start, last, samples, running.plate, width, person_pixels,
                           (info.width, info.height), probes=probes)
    if wider <= width:
        return width, MIN_AREA, cache
    # A small person: the plate at the width that shows them, with the same smallest
    # blob in pixels.
    min_area = MIN_AREA * (width / wider) ** 2
    if probes and wider <= probe:
        samples, cache = [to_width(f, wider) for f in probes], None
    else:   # smaller than the probe shows well: decode again at the wider width
        samples, _, cache = _first_pass(path, start, end, wider, every, cache_bytes)
    running.bootstrap(samples)
    running.plate, _ = repair_plate(running.plate, samples, detector, min_area=min_area)
    return wider, min_area, cache


def _against_plate(path, start, end, plate, width, person_pixels, info, lead_seconds=2.0):
    """Silhouettes against a clean plate, at the working width the person's size asks for.

    The person is measured on :data:`PROBE_FRAMES` frames spread over the first
    ``lead_seconds`` (of a shorter clip, over its start, at the same spacing), as they
    are decoded; those seconds are kept at up to four times ``width`` and then worked
    like the rest, so that footage is decoded once. Only when nobody shows in them is
    the width measured on a dozen frames read by seeking.
    """
    probe = _probe_width(info.width, width)
    # Shrunk to the probe's width as decoded; the extractor takes them on to its own.
    frames = iter_frames(path, start, end, width=probe)
    if info.width <= width:
        ex = SilhouetteExtractor(to_width(plate, width))
    else:
        lead, height, ex, worked = _first_seconds(frames, plate, width, probe,
                                                  max(2, int(lead_seconds * info.fps)))
        if height == 0.0:   # nobody in the first seconds: look over the whole range
            last = info.frame_count - 1 if end is None else min(end, info.frame_count - 1)
            wider = _working_width(path, start, last, [], None, width, person_pixels,
                                   (info.width, info.height), clean_plate=plate)
        else:
            wider = _width_for(height, width, person_pixels, (info.width, info.height))
        if wider > probe and lead:  # a person too small for the probe: the rest wider
            frames.close()
            frames = iter_frames(path, lead[-1][0] + 1, end, width=wider)
        if wider != width:   # the lead worked again, at the wider width
            ex = SilhouetteExtractor(to_width(plate, wider),
                                     min_area=MIN_AREA * (width / wider) ** 2)
            worked = ((i, ex(frame)) for i, frame in lead)
        yield from worked
    for i, frame in frames:
        yield i, ex(frame)


def _first_seconds(frames, plate, width, probe, n_lead):
    """The first ``n_lead`` of ``frames`` (at the ``probe`` width), the person's height in
    them at ``width`` (:class:`_HeightGauge`, 0 if nobody shows), and the extractor at
    ``width`` with the silhouettes it found in them.

    Both are worked as the frames come, while the next ones decode: the height took
    60-85 ms a 1280x720 clip, and the lead's silhouettes as long again, after its
    frames were read. The silhouettes are the ones capture keeps when the person is big
    enough at ``width`` (most footage); otherwise the lead is worked again, wider."""
    every = max(1, n_lead // PROBE_FRAMES)
    gauge = _HeightGauge(to_width(plate, probe), MIN_AREA * (width / probe) ** 2)
    ex = SilhouetteExtractor(to_width(plate, width))
    lead, worked = [], []
    for i, frame in frames:
        if len(lead) % every == 0 and len(lead) < every * PROBE_FRAMES:
            gauge.add(frame)
        lead.append((i, frame))
        worked.append((i, ex(frame)))
        if len(lead) >= n_lead:
            break
    return lead, gauge.height * width / probe, ex, worked


def _person_height(samples, plate=None, min_area=MIN_AREA, n=PROBE_FRAMES):
    """Median height (pixels) of the person's silhouette in ``n`` of ``samples`` against
    ``plate`` (default: their median), or 0 when none shows one."""
    if plate is None:
        plate = median_plate(samples)
    gauge = _HeightGauge(plate, min_area)
    for sample in samples[::max(1, len(samples) // n)][:n]:
        gauge.add(sample)
    return gauge.height


class _HeightGauge:
    """The person's height (pixels) in frames given one at a time against ``plate``:
    the median over the frames where a silhouette shows, 0 while none has."""

    def __init__(self, plate, min_area):
        self._extract = SilhouetteExtractor(plate, min_area=min_area)
        self._heights = []

    def add(self, frame):
        rows = np.flatnonzero(self._extract(frame).any(axis=1))
        if rows.size:
            self._heights.append(rows[-1] - rows[0] + 1)

    @property
    def height(self):
        return float(np.median(self._heights)) if self._heights else 0.0


def _working_width(path, start, end, samples, plate, width, person_pixels, native_size,
                   clean_plate=None, probes=None):
    """The working width at which the person is ``person_pixels`` tall (at least
    ``width``, at most ``native``). Measured on ``samples`` at ``width`` against
    ``plate`` (their running background); when there are none, or the person is too
    small to be found in them, on a dozen frames at up to four times it against
    ``clean_plate`` (the user's, any size) or the frames' median: a dozen of
    ``probes`` (the samples at that width, where the first pass kept them), else
    frames read by seeking (0.13 s a 1280x720 clip). A raised width is rounded up to
    the footage's size over a whole number where one is near (:func:`_whole_factor_width`)."""
    native = native_size[0]
    if native <= width:
        return width
    height = _person_height(samples, plate) if samples else 0.0
    if height == 0.0:
        probe = _probe_width(native, width)
        if probes:
            frames = probes[::max(1, len(probes) // PROBE_FRAMES)][:PROBE_FRAMES]
        else:
            frames = [to_width(f, probe) for f in sample_frames(path, start, end, PROBE_FRAMES)]
        against = None if clean_plate is None else to_width(clean_plate, probe)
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
    whole number in both directions: an exact area average (:func:`~.video.to_width`),
    and the wider picture keeps detail. Without it the rendered benchmark's answers were
    the same, 1.04-1.17x faster, but its silhouettes without a plate overlapped the
    plate's by 0.694 against 0.722 (``docs/benchmarks.md``)."""
    common = math.gcd(int(native_width), int(native_height))
    fits = [native_width // k for k in range(1, common + 1)
            if common % k == 0 and wanted <= native_width // k <= 1.5 * wanted]
    return min(fits) if fits else wanted
