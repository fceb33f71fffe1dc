"""The data of ``bench/index``: a database of a million real templates, and real queries.

Everything is cached under ``build/index-corpus/`` (outside the tracked files; about
45 GB): the corpus of :mod:`bench.index_corpus` (filmed by two processes, ~30 min on two
cores), the database of its first million entries (``db-1000000.sqlite``, 144
components, the default database's count), and the query templates: every
capture window of the Le2i videos of one room, cut by the capture path itself
(:func:`~eigenmotion.core.footage.entries.footage_templates`).
"""

import json
import os
import subprocess
import sys
import time

import numpy as np

from eigenmotion.core import BTreeIndex, MotionDatabase
from eigenmotion.core.footage.entries import footage_templates
from eigenmotion.core.method.database import Entry
from eigenmotion.core.method.eigenspace import Eigenspace
from eigenmotion.core.method.template import MotionTemplate
from eigenmotion.core.method.template_rows import TemplateRows
from tools.package_alias import ROOT

CORPUS = ROOT / "build" / "index-corpus"
DEFAULT_DB = ROOT / "build" / "demo" / "library.sqlite"   # make default-db
LE2I = ROOT.parent / "shared" / "data" / "le2i"
N_PARTS = 2
N_COMPONENTS = 144


def film_corpus():
    """Film the corpus parts that are not cached yet, one process each, in parallel."""
    CORPUS.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(N_PARTS) if not (CORPUS / f"entries-{i}.json").exists()]
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    procs = [subprocess.Popen([sys.executable, "-m", "bench.index_corpus", "--out", str(CORPUS),
                               "--part", f"{i}/{N_PARTS}"], cwd=ROOT, env=env,
                              stdout=open(CORPUS / f"log-{i}.txt", "w"), stderr=subprocess.STDOUT)
             for i in todo]
    if procs:
        print(f"filming the index corpus ({len(procs)} processes; logs in {CORPUS})", flush=True)
    for p in procs:
        if p.wait() != 0:
            raise SystemExit(f"filming the index corpus failed: see {CORPUS}/log-*.txt")


def corpus():
    """(templates as TemplateRows over the cached files, entry rows) of the whole corpus."""
    film_corpus()
    parts, rows = [], []
    for i in range(N_PARTS):
        meta = json.loads((CORPUS / f"entries-{i}.json").read_text())
        n, f = len(meta["entries"]), meta["n_features"]
        parts.append(np.memmap(CORPUS / f"templates-{i}.f16", dtype="<f2", mode="r", shape=(n, f)))
        rows += meta["entries"]
    return TemplateRows(parts[0].shape[1], parts), rows


def large_database(n=1_000_000, seed=0, n_fit=20_000):
    """The database of the corpus' first ``n`` entries (built once, then loaded).

    Its eigenspace is fitted exactly on a seeded ``n_fit``-entry sample, then every entry
    is projected: the streamed fit of all of them (9 passes over 18 GB of templates)
    would take about half an hour on two cores, and the benchmark measures the index.
    """
    path = CORPUS / f"db-{n}.sqlite"
    if not path.exists():
        templates, rows = corpus()
        if n > len(rows):
            raise SystemExit(f"the corpus holds {len(rows)} entries, fewer than {n}")
        t0 = time.perf_counter()
        print(f"building a database of the first {n} of the corpus' {len(rows)} entries",
              flush=True)
        templates = templates.head(n)
        sample = np.sort(np.random.default_rng(seed).choice(n, n_fit, replace=False))
        space = Eigenspace(n_components=N_COMPONENTS).fit(templates.take(sample).to_array())
        coords = np.concatenate([space.transform(b) for b in templates.blocks(rows=4096)])
        db = MotionDatabase(MotionTemplate(), space, BTreeIndex().fit(coords),
                            [Entry(*r) for r in rows[:n]], templates=templates)
        db.save(path)
        print(f"built {path.name} in {time.perf_counter() - t0:.0f} s", flush=True)
    return MotionDatabase.load(path)


def le2i_queries(room, database):
    """Templates (n, F) float32 of every capture window of ``room``'s videos (cached)."""
    cache = CORPUS / f"queries-{room}.npy"
    if cache.exists():
        return np.load(cache)
    videos = sorted((LE2I / room / "Videos").glob("*"))
    if not videos:
        raise SystemExit(f"no Le2i videos under {LE2I / room}")
    rows = [footage_templates(str(v), database)[0] for v in videos]
    templates = np.concatenate([r for r in rows if len(r)]).astype(np.float32)
    CORPUS.mkdir(parents=True, exist_ok=True)
    np.save(cache, templates)
    return templates
