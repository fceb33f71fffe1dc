"""Work on a Ray cluster (issue 18): a build's shards as Ray tasks then their merge, and a
video archive captured a video a task.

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

import contextlib
import json
import os
import pathlib
import subprocess
import sys
import tempfile

from .core.errors import InputError

__all__ = ["build_on_ray", "capture_on_ray"]

ROOT = pathlib.Path(__file__).resolve().parent


@contextlib.contextmanager
def _cluster(address):
    """``ray``, connected to ``address`` (else ``RAY_ADDRESS``, else a local cluster it
    starts and stops) for the block."""
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs the ray package: pip install -r requirements.txt "
                         "(a source checkout's pipeline dependency)") from None
    if not (ROOT / "eigenmotion").is_file():
        raise InputError("--ray runs from a source checkout (its ./eigenmotion launcher), not "
                         "from the installed extension")
    # A task that failed is said once, by the error the caller raises, not again at exit.
    os.environ.setdefault("RAY_IGNORE_UNHANDLED_ERRORS", "1")
    started = not ray.is_initialized()
    if started:
        ray.init(address=address or os.environ.get("RAY_ADDRESS") or None,
                 include_dashboard=False, log_to_driver=False)
    try:
        # Tasks are sent by value: a worker need not import this package (a checkout
        # aliases it at run time).
        ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
        yield ray
    finally:
        if started:
            ray.shutdown()


def _launch(launcher, args):
    """Run ``eigenmotion ARGS`` of this checkout; None when it succeeded, else what went
    wrong (its last ``eigenmotion: error:`` message, else its last line of output)."""
    done = subprocess.run([launcher, *args], capture_output=True, text=True,
                          cwd=str(pathlib.Path(launcher).parent))
    if done.returncode == 0:
        return None
    lines = (done.stderr or done.stdout).strip().splitlines()
    errors = [ln.split("error: ", 1)[1] for ln in lines if ln.startswith("eigenmotion: error: ")]
    return errors[-1] if errors else (lines[-1] if lines else f"exit status {done.returncode}")


def _film_shard(launcher, build_args, index, count):
    """(index, shard file bytes) of ``eigenmotion build BUILD_ARGS --shard index/count``."""
    with tempfile.TemporaryDirectory(prefix="eigenmotion-shard-") as folder:
        out = pathlib.Path(folder) / f"shard{index}.sqlite"
        failed = _launch(launcher, ["build", *build_args, "--shard", f"{index}/{count}",
                                    "--out", str(out), "--quiet"])
        if failed:
            raise RuntimeError(f"shard {index}/{count} failed: {failed}")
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
    from .core.method.build import BuildOptions, merge_shard_files
    from .core.writer_lock import DEFAULT_WAIT

    wait = DEFAULT_WAIT if wait is None else wait
    BuildOptions(output=output, force=force).checked_output()   # before any work
    with _cluster(address) as ray:
        count = shards or max(1, int(ray.cluster_resources().get("CPU", 1)))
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


def _capture_video(launcher, video, out, start, end, database, search):
    """(None or what went wrong, seconds) of ``eigenmotion capture`` of one video into
    ``out``, run in a process of its own."""
    import time

    t0 = time.perf_counter()
    failed = _launch(launcher, ["capture", video, "--db", database, "--json", out, "--quiet",
                                "--search", search, "--start", str(start)]
                     + ([] if end is None else ["--end", str(end)]))
    return failed, time.perf_counter() - t0


def capture_on_ray(items, database, address=None, progress=print, search="exact"):
    """Summary rows of capturing ``items`` (:class:`~.core.footage.batch.BatchItem` not yet
    done) as Ray tasks, in the order given; the database, the videos and the output folder
    must be where every worker sees them (one machine, or shared storage)."""
    from .core.footage.batch import done_row, error_row

    with _cluster(address) as ray:
        task = ray.remote(max_retries=1, num_cpus=1)(_capture_video)
        refs = {task.remote(str(ROOT / "eigenmotion"), item.video, item.out, item.start,
                            item.end, str(database), search): k for k, item in enumerate(items)}
        rows, pending = [None] * len(items), list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            k = refs[ready[0]]
            failed, seconds = ray.get(ready[0])
            if failed:
                rows[k] = error_row(items[k], failed)
            else:
                with open(items[k].out, encoding="utf-8") as fh:
                    rows[k] = done_row(items[k], json.load(fh), seconds)
            progress(f"{rows[k]['status']}: {items[k].video}")
        return rows
