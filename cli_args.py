"""The command line's argument types: each parses one option's text or names what is wrong.

argparse turns an ``ArgumentTypeError`` into ``eigenmotion COMMAND: error: argument
--OPTION: MESSAGE`` and exit status 2, before any work is done.
"""

import argparse
import math

from .core.errors import InputError

__all__ = ["HelpFormatter", "shown", "floats", "threshold", "distance", "frame_index", "seconds",
           "names", "frames", "number_or", "column_pair", "shard"]


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows a default only where it says something: not None, "", False or an empty
    list, and not where the help text already tells the default."""

    def _get_help_string(self, action):
        if action.default in (None, "", False, [], ()) or "default" in (action.help or ""):
            return action.help
        return super()._get_help_string(action)


def shown(text):
    """``text`` with control characters escaped, for the terminal (a file name may hold a
    newline; printed raw it would forge a line of output)."""
    return "".join(c if c.isprintable() else ascii(c)[1:-1] for c in str(text))


def floats(text):
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None


def _number(text, kind, what):
    try:
        return kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None


def _refuse_unless(ok, message):
    if not ok:
        raise argparse.ArgumentTypeError(message)


def threshold(text):
    """``build --threshold``: 'views', 'none' or a positive distance."""
    if text in ("views", "none"):
        return None if text == "none" else text
    value = _number(text, float, "'views', 'none' or a distance")
    _refuse_unless(0 < value < math.inf, f"the threshold must be positive, got {text}")
    return value


def distance(text):
    """``capture --threshold``: a positive, finite distance."""
    value = _number(text, float, "a distance")
    _refuse_unless(0 < value < math.inf, f"the threshold must be a positive distance, got {text}")
    return value


def frame_index(text):
    value = _number(text, int, "a frame number")
    _refuse_unless(value >= 0, f"frames count from 0, got {value}")
    return value


def seconds(text):
    value = _number(text, float, "seconds")
    _refuse_unless(0 <= value < math.inf, f"expected 0 or more seconds, got {text}")
    return value


def shard(text):
    """``build --shard``: I/N."""
    from .core.method.shards import parse_shard

    try:
        return parse_shard(text)
    except InputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def names(text):
    return tuple(v.strip() for v in text.split(",") if v.strip())


def frames(text):
    try:
        a, b = (int(v) for v in text.split("-"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"frames must be A-B (0-based, inclusive), got {text!r}") from None
    if a > b:
        raise argparse.ArgumentTypeError(f"frames {text} are inverted: give A-B with A <= B")
    return a, b


def number_or(word):
    """An argparse type: a number, or None for ``word`` (the value is found from the footage)."""
    def parse(text):
        if text == word:
            return None
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected degrees or {word!r}, got {text!r}") from None
    return parse


def column_pair(text):
    field, sep, fmt = text.partition("=")
    if not sep:
        raise InputError(f"--columns takes FIELD=FORMAT pairs, got {text!r}")
    return field.strip(), fmt.strip()
