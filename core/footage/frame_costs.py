"""Window matches → the per-frame label costs the sequence decoder reads.

A window's score for a motion is how much nearer that motion is than the
nearest *other* motion — ``d(best other) - d(motion)``: the margin for the
window's nearest motion (positive), minus how far behind it is for every
other (negative). A motion none of the retrieved entries shows is put at the
farthest of them (``horizon``), the least it can be. Raw distances, not
distances over each motion's threshold: motions spread differently over the
ring (a walk's threshold is 1.5× a fall's), so dividing by the threshold
would make the wide motions win every frame; the thresholds decide only
whether a segment is accepted
(:class:`~.capture.CaptureAnalyzer`). The margin, not the distance, is
compared because windows of different lengths and contents sit at different
distances from everything: a long window over walking and a fall is near walk
*and* near fall, a short one over the fall alone is clearly fall.

A frame's score for a label is the best score of the windows covering it,
its cost the negative (capped at :data:`CAP`). A window that saw no motion
scores 0 for ``still`` and ``-CAP`` for every motion (a moving window the
reverse), so ``still`` wins only where no moving window speaks; a window whose
figure the picture cuts off does the same for ``unknown``. A one-shot
motion's score applies from ``onset_fraction`` into the window on: templates
weigh a window's later frames more (recency, two phases), so a window matches
a fall once the fall fills its later part, and its first frames are still
what came before. A one-shot motion's longest segment is ``max_stretch``
times its longest database entry; cyclic motions (walk, run) are unbounded.
"""

import numpy as np

from ..avatar.motion_library import loops
from ..method.matcher import STILL, UNKNOWN

__all__ = ["CAP", "FrameCosts"]

CAP = 2.0


class FrameCosts:
    """Label set, duration bounds and frame costs of one database at one frame rate.

    Parameters
    ----------
    database : MotionDatabase
    fps : float
        Frame rate of the footage.
    max_stretch : float
        A one-shot motion's segment lasts at most this times its longest entry.
    onset_fraction : float
        A window's evidence for a one-shot motion starts this far into it.

    Attributes
    ----------
    labels : tuple of str
        The database's motions (sorted), then ``still``, then ``unknown`` (where a
        window's figure is cut off by the picture).
    max_frames : ndarray of float64, shape (n_labels,)
        Longest segment per label in frames (``inf``: unbounded).
    """

    def __init__(self, database, fps, max_stretch, onset_fraction):
        self.onset_fraction = float(onset_fraction)
        codes, names = database.entry_column("motion")
        seconds = (database.entry_column("frame_end") - database.entry_column("frame_start")
                   + 1) / database.entry_column("fps")
        most = np.zeros(len(names))
        np.maximum.at(most, codes, seconds)      # each motion's longest entry
        shown = np.bincount(codes, minlength=len(names)) > 0
        longest = {names[i]: float(most[i]) for i in np.flatnonzero(shown)}
        motions = tuple(sorted(longest))
        self.labels = motions + (STILL, UNKNOWN)
        self._one_shot = np.array([not loops(m) for m in motions] + [False, False])
        self.max_frames = np.where(
            self._one_shot, max_stretch * np.array([longest.get(m, 0.0) for m in self.labels])
            * fps, np.inf)

    def window_scores(self, window):
        """Score vector (n_labels,) float64 of one window (see the module docstring)."""
        n = len(self.labels) - 2   # the motions; then still, then unknown
        score = np.full(n + 2, -CAP)
        if window.motion == STILL or window.cut:
            score[n if window.motion == STILL else n + 1] = 0.0
            return score
        found = dict(window.candidates)
        # A motion none of the retrieved entries shows is at least as far as the farthest
        # of them. (The farthest *candidate* would put it level with the nearest motion
        # when every neighbour shows that one: margin 0 exactly where the window is
        # surest, and the more entries a motion has, the more often.)
        floor = window.horizon if np.isfinite(window.horizon) else max(found.values())
        d = np.array([found.get(m, floor) for m in self.labels[:n]])
        first, second = np.sort(d)[:2] if n > 1 else (d[0], d[0] + CAP)
        score[:n] = np.where(d == first, second, first) - d
        return score

    def frame_costs(self, windows, first, n_frames):
        """Costs (n_frames, n_labels) float64 of frames ``first``.. from ``windows``.

        Frames no window covers (the tail after the last window) copy the nearest
        covered frame.
        """
        best = np.full((n_frames, len(self.labels)), -np.inf)
        for w in windows:
            a, b = w.start - first, w.end - first + 1
            score = self.window_scores(w)
            onset = a + int(self.onset_fraction * (b - a))
            whole = np.where(self._one_shot, -np.inf, score)
            best[a:onset] = np.maximum(best[a:onset], whole)
            best[onset:b] = np.maximum(best[onset:b], score)
        covered = np.isfinite(best).any(axis=1)
        index = np.maximum.accumulate(np.where(covered, np.arange(n_frames), -1))
        index = np.where(index < 0, np.flatnonzero(covered)[0], index)
        return np.clip(-best[index], -CAP, CAP)
