"""Per-frame label costs → segments: a semi-Markov (segmental) Viterbi decoder.

Capture scores every sliding window against every motion; what an animator
needs is one label per frame whose changes sit where the motion changes.
The decoder finds the labelling of least total cost where

* every segment lasts at least ``min_frames`` (no motion is shorter: a run
  of a few frames is a flicker between windows, not a motion),
* a segment of a *bounded* label (a one-shot motion: a fall, a sit-down) lasts
  at most its own ``max_frames`` and is never followed by another segment of
  the same label (one fall is one segment), while an unbounded label (walk,
  run, unknown, still) may last any time,
* every change of label costs ``switch_cost`` (the price of a boundary,
  in the units of the costs: it bridges short gaps of near-equal cost).

It is exact (dynamic programming over segment ends), not a greedy vote, and
costs O(T · L · D) for T frames, L labels and D the longest bounded
duration: unbounded labels are decoded as chains of segments of
``min_frames`` to ``2·min_frames - 1`` frames with free self-transitions,
which can tile any length, so their duration never enters D.
"""

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["Decoded", "decode_segments"]


@dataclass(frozen=True)
class Decoded:
    """One decoded segment: label index and frames ``start``..``end`` (inclusive)."""

    label: int
    start: int
    end: int


def decode_segments(costs, min_frames, max_frames=None, switch_cost=0.0):
    """Least-cost segmentation of a cost sequence.

    Parameters
    ----------
    costs : array-like of float, shape (T, L)
        Cost of giving frame t label l (finite).
    min_frames : int
        Shortest segment (clipped to T, so a short sequence is one segment).
    max_frames : array-like of float, shape (L,), optional
        Longest segment of each label; ``inf`` (the default for all) leaves a
        label unbounded. A finite bound below ``min_frames`` is raised to it.
    switch_cost : float, default 0.0
        Added at every change of label (non-negative).

    Returns
    -------
    list of Decoded
        Ordered, covering frames 0..T-1, neighbours of different labels.
    """
    C = np.asarray(costs, dtype=np.float64)
    if C.ndim != 2 or C.shape[0] == 0 or C.shape[1] == 0:
        raise InputError(f"costs must have shape (frames, labels), got {C.shape}")
    if not np.isfinite(C).all():
        raise InputError("costs must be finite")
    T, L = C.shape
    if int(min_frames) < 1:
        raise InputError(f"min_frames must be at least 1, got {min_frames}")
    if not (np.isfinite(switch_cost) and switch_cost >= 0):
        raise InputError(f"switch_cost must be finite and non-negative, got {switch_cost}")
    dmin = min(int(min_frames), T)
    bound = np.full(L, np.inf) if max_frames is None else np.asarray(max_frames, np.float64)
    if bound.shape != (L,) or np.isnan(bound).any():
        raise InputError(f"max_frames must be {L} numbers, got {max_frames!r}")
    bounded = np.isfinite(bound)
    dcap = np.where(bounded, np.maximum(np.nan_to_num(bound, posinf=0), dmin), 2 * dmin - 1)
    dcap = dcap.astype(np.int64)
    cum = np.vstack([np.zeros(L), np.cumsum(C, axis=0)])
    value, length, before = _forward(cum, dmin, dcap, bounded, float(switch_cost))
    return _backtrack(value, length, before)


def _forward(cum, dmin, dcap, bounded, switch_cost):
    """Tables of the dynamic programme.

    ``value[t, l]``: least cost of frames 0..t-1 ending with a segment of label l;
    ``length[t, l]``: that segment's length; ``before[t, l]``: the best label to
    end at boundary t before a segment of label l starts there (-1 at t = 0).
    """
    T, L = cum.shape[0] - 1, cum.shape[1]
    durations = np.arange(dmin, int(dcap.max()) + 1)
    allowed = durations[:, None] <= dcap[None, :]                         # (D, L)
    # Entering label l from label k: the switch cost, free self-chaining of unbounded
    # labels, never a bounded label after itself.
    transition = np.full((L, L), switch_cost)
    np.fill_diagonal(transition, np.where(bounded, np.inf, 0.0))
    value = np.full((T + 1, L), np.inf)
    length = np.zeros((T + 1, L), dtype=np.int64)
    before = np.full((T + 1, L), -1, dtype=np.int64)
    entry = np.full((T + 1, L), np.inf)
    entry[0] = 0.0
    cols = np.arange(L)
    for t in range(dmin, T + 1):
        starts = t - durations                                            # (D,)
        ok = allowed & (starts >= 0)[:, None]
        s = np.clip(starts, 0, None)
        total = np.where(ok, entry[s] + (cum[t][None, :] - cum[s]), np.inf)
        best = np.argmin(total, axis=0)
        value[t] = total[best, cols]
        length[t] = durations[best]
        into = value[t][:, None] + transition                             # (from, to)
        before[t] = np.argmin(into, axis=0)
        entry[t] = into[before[t], cols]
    return value, length, before


def _backtrack(value, length, before):
    """Segments of the least-cost path, neighbours of one label joined."""
    t = value.shape[0] - 1
    label = int(np.argmin(value[t]))
    out = []
    while t > 0:
        d = int(length[t, label])
        start = t - d
        if out and out[-1].label == label:
            out[-1] = Decoded(label, start, out[-1].end)
        else:
            out.append(Decoded(label, start, t - 1))
        label, t = int(before[start, label]), start
    return out[::-1]
