"""The long-job protocol: generators that yield :class:`Progress` and return a result.

Long work (building a database, capturing, adding footage, keying) is an
``iter_*`` generator. Each step yields one :class:`Progress`; the value it
returns is the job's result; closing it early cancels (the generator undoes
its work in ``finally``). Blender's modal operators advance it a step at a
time; scripts, the CLI and background mode run it through :func:`drive`.
There is no other progress shape and no other driver.
"""

from dataclasses import dataclass

from .errors import CancelledError

__all__ = ["Progress", "drive", "relay"]


@dataclass(frozen=True)
class Progress:
    """How far a job is: ``done`` of ``total`` units, and what it is doing.

    Attributes
    ----------
    done : float
        Units finished (may be fractional within a unit).
    total : float
        Units in the job (frames of the chosen range, clips, clip views).
    message : str
        What is being done, for a status line ("frame 25/150").
    """

    done: float
    total: float
    message: str = ""

    @property
    def fraction(self):
        """``done / total`` clipped to [0, 1] (0 when the total is unknown)."""
        return min(1.0, max(0.0, self.done / self.total)) if self.total > 0 else 0.0


def drive(steps, progress=None, should_cancel=None, cancelled="cancelled"):
    """Run the generator ``steps`` to the end and return its value.

    Parameters
    ----------
    steps : generator of Progress
    progress : callable(Progress), optional
        Called with every step.
    should_cancel : callable() -> bool, optional
        Asked after every step; True closes the generator (which undoes its
        work) and raises :class:`CancelledError` with the message ``cancelled``.
    """
    while True:
        try:
            step = next(steps)
        except StopIteration as done:
            return done.value
        if progress is not None:
            progress(step)
        if should_cancel is not None and should_cancel():
            steps.close()
            raise CancelledError(cancelled)


def relay(steps, rescale):
    """Re-yield a sub-job's steps through ``rescale(Progress) -> Progress``; return its value.

    Closing the outer job closes the sub-job at once (``yield from`` would too,
    but only this form can change each step on the way).
    """
    try:
        while True:
            try:
                step = next(steps)
            except StopIteration as done:
                return done.value
            yield rescale(step)
    finally:
        steps.close()
