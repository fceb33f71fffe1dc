"""Builds on a Ray cluster: the shards of one build as Ray tasks, then their merge (issue 18).

``./eigenmotion build ... --ray [ADDRESS]`` connects to ADDRESS (or ``RAY_ADDRESS``;
with neither, Ray starts a local cluster on this machine), runs shard I of N as
one task each — a worker runs ``eigenmotion build --shard I/N`` of this checkout
in a process of its own, with the ``bpy`` module of its environment, and sends
the shard file back — says each shard as it finishes, runs a failed shard once
more, and merges the shards into ``--out`` (:mod:`.core.method.shards`): the
database a one-machine build makes.

A worker node needs this checkout at the same path and its requirements
installed (``python3.11 -m venv .venv && .venv/bin/pip install -r
requirements.txt``); Ray is a pipeline dependency only: the extension does not
ship it and the panel never imports it.
"""

import os
import pathlib
import subprocess
import sys
import tempfile

from .core.errors import InputError

__all__ = ["build_on_ray"]

ROOT = pathlib.Path(__file__).resolve().parent


def _film_shard(launcher, build_args, index, count):
    """(index, shard file bytes) of ``eigenmotion build BUILD_ARGS --shard index/count``."""
    with tempfile.TemporaryDirectory(prefix="eigenmotion-shard-") as folder:
        out = pathlib.Path(folder) / f"shard{index}.sqlite"
        done = subprocess.run([launcher, "build", *build_args, "--shard", f"{index}/{count}",
                               "--out", str(out), "--quiet"], capture_output=True, text=True,
                              cwd=str(pathlib.Path(launcher).parent))
        if done.returncode:
            lines = (done.stderr or done.stdout).strip().splitlines()
            raise RuntimeError(f"shard {index}/{count} failed: {lines[-1] if lines else done}")
        return index, out.read_bytes()


def build_on_ray(build_args, output, address=None, shards=0, force=False, wait=None,
                 progress=print):
    """Run a build's shards on Ray and merge them into ``output``; returns the database.

    Parameters
    ----------
    build_args : list of str
        The ``build`` options every shard is filmed with (no ``--out``/``--shard``).
    output : str
        The database to write (refused before any task starts, as ``build --out`` is).
    address : str, optional
        A Ray cluster's address; "" or None: ``RAY_ADDRESS``, else a local cluster.
    shards : int
        How many shards (0: the cluster's CPUs).
    """
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs the ray package: pip install -r requirements.txt "
                         "(a source checkout's pipeline dependency)") from None
    from .core.method.build import BuildOptions, merge_shard_files
    from .core.writer_lock import DEFAULT_WAIT

    wait = DEFAULT_WAIT if wait is None else wait
    if not (ROOT / "eigenmotion").is_file():
        raise InputError("--ray runs from a source checkout (its ./eigenmotion launcher), not "
                         "from the installed extension")
    BuildOptions(output=output, force=force).checked_output()   # before any work
    started = not ray.is_initialized()
    # A shard that failed is said once, by the error below, not again by Ray at exit.
    os.environ.setdefault("RAY_IGNORE_UNHANDLED_ERRORS", "1")
    if started:
        ray.init(address=address or os.environ.get("RAY_ADDRESS") or None,
                 include_dashboard=False, log_to_driver=False)
    try:
        count = shards or max(1, int(ray.cluster_resources().get("CPU", 1)))
        # Sent by value: a worker need not import this package (a checkout aliases it).
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
        task = ray.remote(max_retries=1, retry_exceptions=True, num_cpus=1)(_film_shard)
        pending = [task.remote(str(ROOT / "eigenmotion"), list(build_args), i, count)
                   for i in range(count)]
        with tempfile.TemporaryDirectory(prefix="eigenmotion-ray-") as folder:
            paths = []
            while pending:
                ready, pending = ray.wait(pending, num_returns=1)
                try:
                    index, data = ray.get(ready[0])
                except ray.exceptions.RayTaskError as exc:   # failed twice: say why, once
                    raise InputError(f"{getattr(exc, 'cause', exc)} (tried twice)") from None
                path = pathlib.Path(folder) / f"shard{index}.sqlite"
                path.write_bytes(data)
                paths.append(path)
                progress(f"shard {index}/{count} filmed ({len(paths)} of {count})")
            progress(f"merging {count} shards")
            return merge_shard_files(sorted(paths), output, force=force, wait=wait)
    finally:
        if started:
            ray.shutdown()
