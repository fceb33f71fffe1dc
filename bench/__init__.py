"""Benchmarks: ``python -m bench.<name>`` from the repo root (``make bench``).

Each prints a table; targets and findings live in ``docs/benchmarks.md``. Importing this package makes
the repo root importable as ``eigenmotion`` (see ``tools/package_alias.py``).
"""

from tools.package_alias import load_package

load_package()
