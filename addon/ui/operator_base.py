"""Operator bases: one place that reports errors, one that runs long jobs.

Every operator parses its properties, calls one service and reports. The
rule for errors lives here once: an :class:`~...core.errors.EigenmotionError`
is the user's to fix, so it is shown (report and status line) and the operator
is cancelled; anything else is a bug, so after cleaning up it propagates and
Blender prints its traceback.

Long work (building a database, capturing, adding footage) is a generator
that yields :class:`~...core.jobs.Progress` and returns its result. In the UI
a timer advances it a step at a time, so the interface stays alive, the
progress bar follows it and Esc closes the generator (which restores what it
touched). Timers never fire in background mode, so there the job runs through
:func:`~...core.jobs.drive`, the same driver the CLI uses.
"""

import bpy

from ...core.errors import EigenmotionError
from ...core.jobs import drive
from .properties import has_settings


class ReportingOperator:
    """Subclasses implement ``run(context)`` → the message to report on success.

    ``set_status(context, text)`` (optional) mirrors errors into a panel's status line.
    """

    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return has_settings(context)

    def set_status(self, context, text):
        """Show ``text`` in the panel (default: nowhere but the report)."""

    def fail(self, context, exc):
        self.set_status(context, str(exc))
        self.report({"ERROR"}, str(exc))
        return {"CANCELLED"}

    def execute(self, context):
        try:
            message = self.run(context)
        except EigenmotionError as exc:
            return self.fail(context, exc)
        self.report({"INFO"}, message)
        return {"FINISHED"}


class JobOperator(ReportingOperator):
    """Subclasses implement ``steps(context)`` (a generator of Progress),
    ``finish(context, result)`` → the message to report, and ``set_status``."""

    cancelled_message = "cancelled; nothing was written"

    _steps = None
    _timer = None

    def show_progress(self, context, progress):
        """Status line of one step; returns the fraction done for the progress bar."""
        self.set_status(context, f"{progress.message} (Esc cancels)")
        return progress.fraction

    def run(self, context):
        return self.finish(context, drive(self.steps(context)))

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._steps = self.steps(context)
        except EigenmotionError as exc:
            return self.fail(context, exc)
        wm = context.window_manager
        wm.progress_begin(0, 1)
        self._timer = wm.event_timer_add(0.01, window=context.window)
        wm.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def _stop(self, context):
        context.window_manager.event_timer_remove(self._timer)
        context.window_manager.progress_end()

    def modal(self, context, event):
        if event.type == "ESC":
            self._steps.close()  # the generator restores what it touched
            self._stop(context)
            self.set_status(context, self.cancelled_message)
            self.report({"WARNING"}, f"{self.bl_label}: {self.cancelled_message}")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            progress = next(self._steps)
        except StopIteration as done:
            self._stop(context)
            try:
                message = self.finish(context, done.value)
            except EigenmotionError as exc:
                return self.fail(context, exc)
            self.report({"INFO"}, message)
            return {"FINISHED"}
        except EigenmotionError as exc:
            self._stop(context)
            return self.fail(context, exc)
        except BaseException:
            # A bug, not the user's input: no timer or progress bar may outlive it.
            self._stop(context)
            self.set_status(context, f"{self.bl_label} failed (see the console)")
            raise
        context.window_manager.progress_update(self.show_progress(context, progress))
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        return {"RUNNING_MODAL"}
