"""The one window cutter, the one long-job protocol and the build's numeric half (pure numpy)."""

import cv2
import numpy as np
import pytest

from eigenmotion.core import InputError, MotionTemplate, build_database
from eigenmotion.core.errors import CancelledError
from eigenmotion.core.footage.service import iter_capture_video
from eigenmotion.core.footage.windows import WindowCutter, WindowPlan, iter_windows
from eigenmotion.core.generated.synthetic import render_clip
from eigenmotion.core.jobs import Progress, drive, relay
from eigenmotion.core.method.build import ClipDatabaseBuilder


def test_capture_schedule_ends_every_stride_from_the_first_frame():
    plan = WindowPlan(MotionTemplate(size=16), (4, 6), 3)
    clip = render_clip("walk", 20, shape=(60, 80))
    windows = list(iter_windows(((i + 5, m) for i, m in enumerate(clip)), plan))
    # Frames 5..24: a window may end every third frame counted from frame 5 (7, 10, ...,
    # 22), of each length once that many frames have arrived, shorter first.
    ends = sorted({w.end for w in windows})
    assert ends == [10, 13, 16, 19, 22]
    assert [(w.start, w.end) for w in windows if w.end == 10] == [(7, 10), (5, 10)]
    for w in windows:  # each window is the template of exactly its frames
        own = plan.window(w.start, w.end, clip[w.start - 5:w.end - 4] > 0)
        assert own.empty == w.empty and own.cut == w.cut
        if w.template is not None:
            np.testing.assert_array_equal(own.template, w.template)
    assert any(w.template is not None for w in windows)


def test_spans_are_cut_in_their_order_and_reading_stops_after_the_last():
    plan = WindowPlan(MotionTemplate(size=16), (4, 6), 3)
    clip = render_clip("walk", 30, shape=(60, 80))
    read = []

    def frames():
        for i, m in enumerate(clip):
            read.append(i)
            yield i, m
    spans = [(10, 15), (12, 15), (2, 5)]
    windows = list(iter_windows(frames(), plan, spans))
    assert [(w.start, w.end) for w in windows] == [(2, 5), (10, 15), (12, 15)]
    assert read[-1] == 15
    np.testing.assert_allclose(windows[1].template, plan.template.transform(clip[10:16]),
                               atol=1e-7)


def test_empty_windows_say_why_and_frames_must_be_consecutive():
    plan = WindowPlan(MotionTemplate(size=16), (4,), 4)
    still = np.repeat(render_clip("walk", 2, shape=(60, 80))[:1], 4, axis=0)
    empty = np.zeros_like(still)
    cutter = WindowCutter(plan)
    got = [w for i, m in enumerate(np.concatenate([still, empty])) for w in cutter.push(i, m)]
    assert [(w.start, w.empty) for w in got] == [(0, "still"), (4, "nobody")]
    with pytest.raises(InputError, match="frames must be consecutive: got 10 after 7"):
        cutter.push(10, empty[0])


def test_plan_scales_the_frame_step_to_the_footage(synthetic_db_inputs):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=MotionTemplate(size=32, step=2))  # entries at 24 fps
    plan = WindowPlan.for_footage(db, 48.0, window_seconds=(1.0, 0.5), stride_seconds=0.25)
    assert plan.template.step == 4 and plan.lengths == (24, 48) and plan.stride == 12
    with pytest.raises(InputError, match="fps must be positive, got 0"):
        WindowPlan.for_footage(db, 0)


def test_drive_relay_and_cancel():
    closed = []

    def job(n):
        try:
            for i in range(n):
                yield Progress(i, n, f"step {i + 1}/{n}")
            return "done"
        finally:
            closed.append(n)

    def outer():
        value = yield from relay(job(4), lambda p: Progress(p.done / 2, 2, p.message))
        yield Progress(2, 2, "last")
        return value
    seen = []
    assert drive(outer(), seen.append) == "done"
    assert [p.fraction for p in seen] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert Progress(3, 0).fraction == 0.0 and Progress(5, 2).fraction == 1.0
    with pytest.raises(CancelledError, match="stopped; nothing was written"):
        drive(job(10), should_cancel=lambda: True, cancelled="stopped; nothing was written")
    assert closed == [4, 10]  # the cancelled job was closed, so it could clean up


def test_capture_progress_counts_the_chosen_range(synthetic_db_inputs, tmp_path):
    mt, X, entries = synthetic_db_inputs
    db = build_database(X, entries, template=mt)
    folder = tmp_path / "frames"
    folder.mkdir()
    for i, mask in enumerate(render_clip("walk", 120, shape=(120, 160))):
        cv2.imwrite(str(folder / f"f{i:04d}.png"), np.where(mask[..., None] > 0, 30, 200)
                    .astype(np.uint8).repeat(3, axis=2))
    plate = np.full((120, 160, 3), 200, np.uint8)
    steps = iter_capture_video(str(folder), db, start=50, end=99, plate=plate)
    progress = []
    try:
        while True:
            progress.append(next(steps))
    except StopIteration as done:
        doc, segments = done.value
    assert {p.total for p in progress} == {50}
    assert [p.done for p in progress] == [0, 25]
    assert progress[0].message == "frame 0/50"
    assert segments[0].start_frame == 50 and segments[-1].end_frame == 99


def test_clip_builder_skips_views_without_motion_and_calibrates_thresholds():
    mt = MotionTemplate(size=16)
    views = [(0.0, 0.0), (90.0, 0.0), (180.0, 0.0)]
    builder = ClipDatabaseBuilder(mt, views)
    for motion in ("walk", "jump", "fall"):
        clip = np.stack([render_clip(motion, 20, az, 0.0, shape=(60, 80)) for az, _ in views],
                        axis=1)
        assert builder.add_clip(clip, motion, f"EM_{motion}", 1, 30.0) == 3
    still = np.repeat(render_clip("walk", 2, 0.0, shape=(60, 80))[:1, None], 3, axis=1)
    moving = render_clip("wave", 20, 0.0, shape=(60, 80))
    clip = np.concatenate([np.repeat(still, 20, axis=0)[:, :2], moving[:, None]], axis=1)
    assert builder.add_clip(clip, "wave", "EM_wave", 1, 30.0) == 1  # two views see no motion
    with pytest.raises(InputError, match="action 'EM_stand' does not move: no camera sees any"):
        builder.add_clip(np.repeat(still, 10, axis=0), "stand", "EM_stand", 1, 30.0)
    with pytest.raises(InputError, match=r"expected \(frames, 3 views, height, width\)"):
        builder.add_clip(still[:, :2], "stand", "EM_stand", 1, 30.0)
    db = builder.fit()
    assert len(db) == 10 and db.entries[-1].azimuth_deg == 180.0
    assert db.entries[0].frame_end == 20 and db.threshold > 0
    assert set(db.motion_thresholds) == {"walk", "jump", "fall"}  # wave: one view, no own
    fixed = ClipDatabaseBuilder(mt, views, threshold=0.5)
    fixed.templates_, fixed.entries_ = builder.templates_, builder.entries_
    assert fixed.fit().threshold == 0.5 and not fixed.fit().motion_thresholds
