"""The operator bases: errors reported once, and a modal job never outlives an exception.

Background mode has no window to run a modal operator in, so the modal loop is
driven here by hand with a recording window manager.
"""

import sqlite3
from types import SimpleNamespace

import pytest

TIMER, ESC = SimpleNamespace(type="TIMER"), SimpleNamespace(type="ESC")


@pytest.fixture
def job(registered):
    from eigenmotion.addon.ui.operator_base import JobOperator
    from eigenmotion.core.jobs import Progress

    calls = []

    class WindowManager:
        def event_timer_remove(self, timer):
            calls.append(("timer removed", timer))

        def progress_end(self):
            calls.append(("progress ended",))

        def progress_update(self, value):
            calls.append(("progress", value))

    class Job(JobOperator):
        bl_label = "Test Job"

        def report(self, kind, message):
            calls.append(("report", *kind, message))

        def set_status(self, context, text):
            calls.append(("status", text))

        def finish(self, context, result):
            return f"finished with {result}"

    def start(failure):
        def steps():
            try:
                yield Progress(1, 4, "one")
                if failure is not None:
                    raise failure
                return 42
            finally:
                calls.append(("closed",))
        op = Job()
        op._steps, op._timer = steps(), "timer"
        return op
    context = SimpleNamespace(window_manager=WindowManager(), screen=None)
    return start, context, calls


def test_a_foreign_error_stops_the_timer_and_the_progress_bar(job):
    start, context, calls = job
    op = start(sqlite3.OperationalError("disk I/O error"))
    assert op.modal(context, TIMER) == {"RUNNING_MODAL"}
    assert calls == [("status", "one (Esc cancels)"), ("progress", 0.25)]
    with pytest.raises(sqlite3.OperationalError, match="disk I/O error"):
        op.modal(context, TIMER)
    assert ("timer removed", "timer") in calls and ("progress ended",) in calls
    assert ("status", "Test Job failed (see the console)") in calls


def test_an_input_error_is_reported_and_cancels(job):
    from eigenmotion.core.errors import InputError

    start, context, calls = job
    op = start(InputError("the footage has zero frames"))
    op.modal(context, TIMER)
    assert op.modal(context, TIMER) == {"CANCELLED"}
    assert ("timer removed", "timer") in calls and ("progress ended",) in calls
    assert ("report", "ERROR", "the footage has zero frames") in calls
    assert ("status", "the footage has zero frames") in calls


def test_esc_closes_the_job_and_the_end_reports_the_result(job):
    start, context, calls = job
    op = start(None)
    op.modal(context, TIMER)
    assert op.modal(context, ESC) == {"CANCELLED"}
    assert ("closed",) in calls and ("progress ended",) in calls
    assert ("report", "WARNING", "Test Job: cancelled; nothing was written") in calls
    calls.clear()
    op = start(None)
    op.modal(context, TIMER)
    assert op.modal(context, TIMER) == {"FINISHED"}
    assert ("report", "INFO", "finished with 42") in calls and ("progress ended",) in calls
