"""The one exception family raised by Eigenmotion.

Every error a user can trigger derives from :class:`EigenmotionError`, so the
add-on and the CLI can catch one type and show its message unchanged. The
subclasses say *what kind* of thing went wrong, which tests and callers use to
tell bad arguments from bad files.
"""

__all__ = [
    "EigenmotionError",
    "InputError",
    "StillMotionError",
    "NotFittedError",
    "DatabaseError",
    "CancelledError",
]


class EigenmotionError(Exception):
    """Base class of every error raised on purpose by Eigenmotion."""


class InputError(EigenmotionError, ValueError):
    """An argument has the wrong type, shape, dtype or value."""


class StillMotionError(InputError):
    """A silhouette sequence contains no motion, so it has no motion template.

    Callers that analyse footage treat this as the answer "still" rather than
    as a failure.
    """


class NotFittedError(EigenmotionError, RuntimeError):
    """A model was used before ``fit`` was called."""


class DatabaseError(EigenmotionError, OSError):
    """A motion database file is missing, unreadable, corrupt or incompatible."""


class CancelledError(EigenmotionError):
    """The user stopped a long operation; nothing was written."""
