"""A modal operator that drives a step generator: progress bar, Esc, background fallback.

Long work (building a database, capturing footage) is written as a generator
that yields progress and returns its result. In the UI a timer advances it a
step at a time, so the interface stays alive, the status line follows it and
Esc closes the generator (which restores what it touched). Timers never fire
in background mode, so there the whole generator runs synchronously.
"""

import bpy

from ..core.errors import EigenmotionError
from .properties import has_settings


class StepsOperatorMixin:
    """Subclasses implement ``steps(context)`` (a generator), ``finish(context, result)``,
    ``progress(context, step)`` (→ fraction 0..1) and ``set_status(context, text)``."""

    bl_options = {"REGISTER", "UNDO"}
    cancelled_message = "cancelled; nothing was written"

    _steps = None
    _timer = None

    @classmethod
    def poll(cls, context):
        return has_settings(context)

    def _fail(self, context, exc):
        self.set_status(context, str(exc))
        self.report({"ERROR"}, str(exc))
        return {"CANCELLED"}

    def execute(self, context):
        try:
            steps = self.steps(context)
            while True:
                next(steps)
        except StopIteration as done:
            self.finish(context, done.value)
            return {"FINISHED"}
        except EigenmotionError as exc:
            return self._fail(context, exc)

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            self._steps = self.steps(context)
        except EigenmotionError as exc:
            return self._fail(context, exc)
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
            step = next(self._steps)
        except StopIteration as done:
            self._stop(context)
            self.finish(context, done.value)
            return {"FINISHED"}
        except EigenmotionError as exc:
            self._stop(context)
            return self._fail(context, exc)
        context.window_manager.progress_update(self.progress(context, step))
        for area in context.screen.areas if context.screen else ():
            if area.type == "VIEW_3D":
                area.tag_redraw()
        return {"RUNNING_MODAL"}


CLASSES = ()
