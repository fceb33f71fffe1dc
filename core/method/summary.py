"""A plain-data description of a motion database, for the panel and the CLI.

The operator and ``eigenmotion info`` both call :func:`summarise_database`,
so the sidebar and the terminal always say the same thing about a file.
"""

import numpy as np

from .database import MotionDatabase

__all__ = ["summarise_database", "format_summary"]


def summarise_database(path):
    """Open a database read-only and describe it.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    dict
        JSON-friendly: ``path``, ``entries``, ``motions`` (id → entry count),
        ``views`` (distinct camera directions), ``n_components``,
        ``explained_variance`` (fraction kept), ``template`` (parameters),
        ``index`` (key digits and sections, and the k-means cells of approximate
        search: None for a file that has none stored), ``threshold`` and
        ``motion_thresholds`` (motion id → threshold, may be empty).

    Raises
    ------
    DatabaseError
        The file is missing, corrupt or of another schema.
    """
    with MotionDatabase.load(path) as db:
        quantiser = db.index.quantiser_
        return {
            "path": str(path),
            "entries": len(db),
            "motions": db.motion_counts(),
            "views": _view_count(db),
            "n_components": db.eigenspace.n_components_,
            "explained_variance": round(float(db.eigenspace.explained_variance_ratio_.sum()), 4),
            "template": db.template.get_params(),
            "index": {"n_digits": quantiser.n_digits_, "n_sections": quantiser.n_sections_,
                      "cells": db.index.stored_cell_count()},
            "threshold": db.threshold,
            "motion_thresholds": dict(sorted(db.motion_thresholds.items())),
        }


def _cells(index):
    cells = index.get("cells")
    if cells is None:
        return "no cells stored (fitted at the first approximate search)"
    return f"{cells} k-means cell{'s' if cells != 1 else ''}"


def _mode(t):
    if t["mode"] == "both":
        return f"motion beside posture ({100 * t['pose_weight']:.0f}% posture)"
    return t["mode"]


def format_summary(summary):
    """Human-readable lines of a :func:`summarise_database` result."""
    t = summary["template"]
    threshold = "none (nearest motion always accepted)" if summary["threshold"] is None \
        else f"{summary['threshold']:.4g}"
    motions = ", ".join(f"{m} ({n})" for m, n in summary["motions"].items())
    per = ", ".join(f"{m} {t:.3g}" for m, t in summary.get("motion_thresholds", {}).items())
    return "\n".join([
        f"Motion database: {summary['path']}",
        f"  entries: {summary['entries']} from {summary['views']} views",
        f"  motions: {motions}",
        f"  eigenspace: {summary['n_components']} components, "
        f"{100 * summary['explained_variance']:.1f}% of the variance",
        f"  template: {t['size']}x{t['size']} blocks, {_mode(t)}, step {t['step']}, "
        f"{t['phases']} phase{'s' if t['phases'] != 1 else ''}, filter {t['filter'] or 'none'}",
        f"  B-tree key: {summary['index']['n_digits']} digits x "
        f"{summary['index']['n_sections']} sections; approximate search: " + _cells(summary["index"]),
        f"  threshold: {threshold}" + (" (motions without their own)" if per else ""),
        *([f"  per motion: {per}"] if per else []),
    ])


def _view_count(db):
    """Distinct (azimuth, elevation) pairs: each coordinate numbered by its distinct
    values, then the pairs of numbers counted (a sort of pairs of floats took 1 s at a
    million entries)."""
    _, az = np.unique(db.entry_column("azimuth_deg"), return_inverse=True)
    levels, el = np.unique(db.entry_column("elevation_deg"), return_inverse=True)
    return int(np.unique(az.astype(np.int64) * len(levels) + el).size)
