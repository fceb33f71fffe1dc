"""One frame against a background plate → the person's silhouette.

Each frame is first corrected by a per-channel gain fitted on the background
(exposure and white balance that drift), then compared with the plate in a
way that ignores shadows and lighting changes (darker or brighter, same
chromaticity), and cleaned with morphology. A frame in which most of the
picture changed is a lighting or camera event, never a person: it has no
silhouette. The person is the largest blob, tracked from frame to frame (near
where they were, and of several blobs the one that moves) so that a chair
moved in a corner, or the ghost of where someone stood, does not take over.
"""

import cv2
import numpy as np

from ..errors import InputError
from .video import to_width

__all__ = ["GAIN_EVERY", "MIN_AREA", "SilhouetteExtractor", "differs"]

GAIN_EVERY = 10  # frames between two fits of the exposure gain (0.4 s at 25 fps)
MIN_AREA = 0.002  # the smallest blob that can be a person, as a share of a 160-pixel-wide frame
MOVING_SHARE = 0.02  # a blob moves when this share of its pixels changed since the last frame


def differs(difference, threshold):
    """bool (h, w): pixels whose colour ``difference`` (float32, (h, w, 3)) from the
    plate is longer than ``threshold`` (Euclidean distance over B, G and R)."""
    return cv2.transform(difference * difference, np.ones((1, 3), np.float32)) > threshold ** 2


def _scaled(image, gain):
    """float32 ``image`` (h, w, 3) with each channel times ``gain`` (3,). A colour
    transform by the diagonal matrix: numpy's broadcast over a last axis of 3 took
    0.89 ms a 394x222 frame, this 0.11 ms, the same numbers."""
    return cv2.transform(image, np.diag(np.asarray(gain, np.float32)))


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
    track_hold : bool
        Whether :attr:`hold` is worked out (True); a caller whose background does
        not learn turns it off and saves the per-frame motion test.
    hold : ndarray of uint8 or None
        Where a running background must not learn from the last frame: around
        the tracked person while they keep still after they have been seen
        moving (a blob is one person from frame to frame while it overlaps
        where they were), so that someone who stops, sits or lies after a
        fall is not absorbed. ``None`` while nobody is tracked, while the
        person moves (they are not absorbed then, and a lamp switched on
        beside them must be learnt), and for a blob that never moved (a
        ghost, or furniture that changed, fades into the background).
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
        self._seen = None      # the last frame and the gain it was seen with
        self._moved = False    # whether the tracked blob has been seen moving
        self.hold = None
        self.track_hold = True  # whether to work out ``hold`` (a running background reads it)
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

    def __call__(self, frame):
        """Silhouette (uint8 0/255, plate shape) of the person in one BGR frame."""
        small = to_width(frame, self.plate.shape[1])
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
                f = _scaled(f, self._g)
        self._seen = (small, self._g if self.compensate_gain and self._apply_gain else None)
        fg = differs(f - self._plate_f, self.threshold)
        # The shadow test only where the colour changed: a few percent of the frame.
        changed = np.flatnonzero(fg)
        px = f.reshape(-1, 3)[changed]
        s = px.sum(axis=1) + 1.0
        ratio = s / self._plate_sum[changed]
        # Chromaticity at the changed pixels only: the plate's, over the whole picture,
        # cost a running background 1.8 ms a 394x222 frame each time it moved.
        plate_chroma = self._plate_f.reshape(-1, 3)[changed] / self._plate_sum[changed, None]
        chroma = np.abs(px / s[:, None] - plate_chroma).sum(axis=1)
        shadow = (ratio > self.shadow_ratio[0]) & (ratio < self.shadow_ratio[1]) & \
            (chroma < self.chroma_tolerance)
        mask = np.zeros(fg.size, np.uint8)
        person = changed[~shadow]
        mask[person] = 255
        mask = mask.reshape(fg.shape)
        self.event = person.size > self.event_fraction * fg.size
        if self.event:  # not a person: nothing to match, nothing to track
            self._last, self._previous, self._mask, self._g = None, small, None, None
            self.hold, self._moved = None, False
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
            self._last = self._mask = self.hold = None
            self._moved = False
            return np.zeros_like(mask)
        score = areas[blobs]
        if self._last is not None:
            # Big and near where the person was: area discounted by distance moved.
            diag = float(np.hypot(*mask.shape))
            moved = np.linalg.norm(centres[blobs + 1] - self._last, axis=1)
            score = score / (1.0 + 4.0 * moved / diag)
        moving = np.zeros(blobs.size)
        if previous is not None and (blobs.size > 1 or self.track_hold):
            change = cv2.cvtColor(cv2.absdiff(frame, previous), cv2.COLOR_BGR2GRAY)
            now = change > self.threshold / 2
            moving = np.bincount(labels[now], minlength=n)[blobs + 1] / areas[blobs]
        if blobs.size > 1:
            # Of several blobs, the one that is moving now is the person: a ghost left
            # where they stood, or a chair they moved, does not change between frames.
            score = score * (1.0 + 4.0 * moving)
        k = int(np.argmax(score))  # the first of equals, as max() picked
        best = int(blobs[k]) + 1
        self._last = centres[best]
        out = (labels == best).astype(np.uint8) * 255
        # Fill interior holes (a shirt the colour of the wall behind it).
        filled = out.copy()
        cv2.floodFill(filled, None, (0, 0), 255)
        out |= 255 - filled
        if self.track_hold:
            self._track(out, moving[k])
        else:
            self._mask = out
        return out

    def _track(self, out, moving):
        """Take the new silhouette ``out``, whose share ``moving`` of pixels changed since
        the last frame, and update :attr:`hold`. Held only while still: a person who
        moves is not absorbed anyway, and what the plate must learn meanwhile (a lamp
        switched on beside them) is learnt."""
        same = self._mask is not None and bool(cv2.bitwise_and(out, self._held_area()).any())
        self._moved = (same and self._moved) or moving >= MOVING_SHARE
        self._mask = out
        self.hold = self._held_area() if self._moved and moving < MOVING_SHARE else None

    @property
    def corrected(self):
        """The last frame (uint8, plate shape) with the exposure gain divided out: what
        a running background learns from, so that it learns what changed in the room
        and leaves a drift of the camera's exposure to the gain."""
        small, gain = self._seen
        if gain is None:
            return small
        return np.clip(_scaled(small.astype(np.float32), gain), 0, 255).astype(np.uint8)

    def _held_area(self):
        """The last silhouette grown by the closing kernel: the person and their edges."""
        return cv2.dilate(self._mask, self._close)

    def _gain(self, f):
        """Per-channel factor (3,) that takes ``f``'s background to the plate's.

        Fitted as the median ratio over a grid of pixels away from the last
        silhouette, so the person does not pull it; 1 where too few are left.
        """
        grid = (slice(None, None, 4), slice(None, None, 4))
        away = np.ones(f.shape[:2], bool) if self._mask is None else self._held_area() == 0
        away = away[grid] & (self._plate_f[grid].min(axis=2) > 16)  # not black: a ratio
        if np.count_nonzero(away) < 0.2 * away.size:
            return np.ones(3, np.float32)
        ratio = (self._plate_f[grid][away] + 1.0) / (f[grid][away] + 1.0)
        return np.median(ratio, axis=0).astype(np.float32)
