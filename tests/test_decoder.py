"""The sequence decoder on synthetic cost sequences with known boundaries (pure numpy)."""

import itertools

import numpy as np
import pytest

from eigenmotion.core import InputError
from eigenmotion.core.footage.decoder import decode_segments


def costs_of(labels, n_labels, noise=0.0, seed=0):
    """Cost 0 for the true label, 1 for the others, plus uniform noise."""
    labels = np.asarray(labels)
    costs = 1.0 - np.eye(n_labels)[labels]
    return costs + np.random.default_rng(seed).uniform(0, noise, costs.shape)


def spans(decoded):
    return [(d.label, d.start, d.end) for d in decoded]


def test_known_boundaries_are_found_through_noise():
    truth = [0] * 30 + [1] * 20 + [2] * 50
    decoded = decode_segments(costs_of(truth, 3, noise=0.9), min_frames=5)
    assert spans(decoded) == [(0, 0, 29), (1, 30, 49), (2, 50, 99)]


def test_no_segment_is_shorter_than_min_frames():
    # A 3-frame blip: stretching it to 8 frames would cost more than it saves.
    truth = [0] * 20 + [1] * 3 + [0] * 20
    assert spans(decode_segments(costs_of(truth, 2), min_frames=8)) == [(0, 0, 42)]
    assert spans(decode_segments(costs_of(truth, 2), min_frames=3)) == \
        [(0, 0, 19), (1, 20, 22), (0, 23, 42)]


def test_a_bounded_label_is_one_segment_no_longer_than_its_bound():
    # Label 1 (a fall) is cheapest for 40 frames, but a fall lasts at most 15 and is
    # never followed by itself: with a price on switching, one fall, then label 2.
    costs = costs_of([0] * 10 + [1] * 40 + [2] * 10, 3)
    costs[10:50, 2] = 0.5
    decoded = decode_segments(costs, min_frames=4, max_frames=[np.inf, 15, np.inf],
                              switch_cost=5.0)
    assert spans(decoded) == [(0, 0, 9), (1, 10, 24), (2, 25, 59)]
    # Free to switch, falls may recur, each at most 15 frames, never back to back.
    decoded = decode_segments(costs, min_frames=4, max_frames=[np.inf, 15, np.inf])
    assert all(d.end - d.start + 1 <= 15 for d in decoded if d.label == 1)
    assert all(a.label != b.label for a, b in zip(decoded, decoded[1:]))
    # Unbounded labels run for any length (here 100 frames with min_frames 4).
    assert spans(decode_segments(costs_of([0] * 100, 2), min_frames=4)) == [(0, 0, 99)]


def test_the_switch_cost_bridges_a_slightly_better_gap():
    costs = costs_of([0] * 60, 2)
    costs[25:35, 1] = costs[25:35, 0] - 0.1   # ten frames where label 1 is 0.1 better
    assert len(decode_segments(costs, min_frames=3)) == 3
    assert spans(decode_segments(costs, min_frames=3, switch_cost=1.0)) == [(0, 0, 59)]


def brute_force(costs, min_frames, max_frames, switch_cost):
    """Least cost over every labelling that keeps the rules (small inputs only)."""
    T, L = costs.shape
    best = np.inf
    for labels in itertools.product(range(L), repeat=T):
        runs = [(k, len(list(g))) for k, g in itertools.groupby(labels)]
        if any(n < min(min_frames, T) or n > max_frames[k] for k, n in runs):
            continue
        best = min(best, costs[np.arange(T), labels].sum() + switch_cost * (len(runs) - 1))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_the_decoder_finds_the_least_cost_labelling(seed):
    rng = np.random.default_rng(seed)
    costs = rng.uniform(-1, 1, (9, 3))
    max_frames = np.array([np.inf, 3.0, np.inf])
    for min_frames, switch in ((1, 0.0), (2, 0.3), (3, 0.0)):
        decoded = decode_segments(costs, min_frames, max_frames, switch)
        labels = np.concatenate([[d.label] * (d.end - d.start + 1) for d in decoded])
        total = costs[np.arange(9), labels].sum() + switch * (len(decoded) - 1)
        assert total == pytest.approx(brute_force(costs, min_frames, max_frames, switch))


def test_a_sequence_shorter_than_min_frames_is_one_segment():
    assert spans(decode_segments(costs_of([1, 1, 0], 2), min_frames=5)) == [(1, 0, 2)]


@pytest.mark.parametrize("kwargs, message", [
    (dict(costs=np.zeros((0, 2)), min_frames=1), r"costs must have shape \(frames, labels\), got \(0, 2\)"),
    (dict(costs=np.full((3, 2), np.nan), min_frames=1), "costs must be finite"),
    (dict(costs=np.zeros((3, 2)), min_frames=0), "min_frames must be at least 1, got 0"),
    (dict(costs=np.zeros((3, 2)), min_frames=1, switch_cost=-1.0),
     "switch_cost must be finite and non-negative, got -1.0"),
    (dict(costs=np.zeros((3, 2)), min_frames=1, max_frames=[1.0]),
     r"max_frames must be 2 numbers, got \[1.0\]"),
])
def test_bad_inputs_are_named(kwargs, message):
    with pytest.raises(InputError, match=message):
        decode_segments(**kwargs)
