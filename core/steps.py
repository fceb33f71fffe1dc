"""Drive a step generator to its result: the synchronous form of every long job.

Long work (capture, adding footage, keying) is a generator that yields
progress and returns its result, so that Blender's modal operators can run it
a step at a time; scripts and the CLI run it through :func:`drive`.
"""

from .errors import CancelledError

__all__ = ["drive"]


def drive(steps, on_step=None, should_cancel=None, cancelled="cancelled"):
    """Run ``steps`` to the end and return its value.

    Parameters
    ----------
    steps : generator
    on_step : callable(step), optional
        Called with every yielded value.
    should_cancel : callable() -> bool, optional
        Asked after every step; True closes the generator (which undoes its
        work) and raises :class:`CancelledError` with the message ``cancelled``.
    """
    while True:
        try:
            step = next(steps)
        except StopIteration as done:
            return done.value
        if on_step is not None:
            on_step(step)
        if should_cancel is not None and should_cancel():
            steps.close()
            raise CancelledError(cancelled)
