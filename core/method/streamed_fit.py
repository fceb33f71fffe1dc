"""The eigenspace of more templates than memory holds: a streamed randomized range finder.

The exact fit (:meth:`~.eigenspace.Eigenspace.fit`) holds the centred
templates in float64 and their ``n × n`` Gram matrix: 3.7 GB for a
ten-minute take. Here the centred templates ``Xc`` (n × d) are never formed:
every product with them is accumulated over blocks of rows
(:meth:`~.template_rows.TemplateRows.blocks`), so memory is a few ``n × l``
and ``d × l`` matrices for ``l`` probe directions.

Method (Halko, Martinsson & Tropp 2011, algorithms 4.4 and 5.1): a Gaussian
probe ``Ω`` (d × l, seeded: the same templates always give the same
eigenspace), ``Q = orth(Xc Ω)``, :data:`POWER_ITERATIONS` rounds of
``Q = orth(Xc orth(Xcᵀ Q))`` to sharpen it to the leading subspace, then the
SVD of the small ``Qᵀ Xc``. Its squared singular values are the leading
eigenvalues of ``XcᵀXc``; the total variance is summed exactly on the way, so
"95 % of the variance" means the same as in the exact fit. When the ``l``
directions do not yet hold the components asked for, ``l`` doubles.
"""

import numpy as np

__all__ = ["FIT_IN_MEMORY_BYTES", "POWER_ITERATIONS", "streamed_eigenpairs"]

# The exact fit up to this size of float64 templates: it peaks near 2.5 times that (the
# float32 input, the centred float64 copy, then its squares or the components), ~330 MB.
FIT_IN_MEMORY_BYTES = 128 << 20
POWER_ITERATIONS = 3
FIRST_PROBES = 256
OVERSAMPLE = 16


def _mean_and_total(rows):
    total_sum = np.zeros(rows.n_features)
    squares = 0.0
    for block in rows.blocks():
        b = block.astype(np.float64)
        total_sum += b.sum(axis=0)
        squares += float((b ** 2).sum())
    mean = total_sum / len(rows)
    return mean, squares - len(rows) * float(mean @ mean)


def _times(rows, mean, right):
    """``Xc @ right`` (n × l), a block of rows at a time."""
    out, start = np.empty((len(rows), right.shape[1])), 0
    for block in rows.blocks():
        b = block.astype(np.float64) - mean
        out[start:start + b.shape[0]] = b @ right
        start += b.shape[0]
    return out


def _transposed_times(rows, mean, left):
    """``Xcᵀ @ left`` (d × l), a block of rows at a time."""
    out, start = np.zeros((rows.n_features, left.shape[1])), 0
    for block in rows.blocks():
        b = block.astype(np.float64) - mean
        out += b.T @ left[start:start + b.shape[0]]
        start += b.shape[0]
    return out


def _leading(rows, mean, n_probes, seed):
    probe = np.random.default_rng(seed).standard_normal((rows.n_features, n_probes))
    q, _ = np.linalg.qr(_times(rows, mean, probe))
    for _ in range(POWER_ITERATIONS):
        z, _ = np.linalg.qr(_transposed_times(rows, mean, q))
        q, _ = np.linalg.qr(_times(rows, mean, z))
    _, s, vt = np.linalg.svd(_transposed_times(rows, mean, q).T, full_matrices=False)
    return s ** 2, vt


def streamed_eigenpairs(rows, enough, seed=0):
    """Leading eigenpairs of the rows' scatter matrix ``XcᵀXc``, streamed.

    Parameters
    ----------
    rows : TemplateRows
    enough : callable(evals, total) -> bool
        Whether the eigenvalues found (descending) hold every component wanted.
    seed : int
        Seed of the probe.

    Returns
    -------
    mean : ndarray of float64, shape (d,)
    evals : ndarray of float64, shape (m,)
        Descending, numerically zero ones dropped.
    components : ndarray of float64, shape (m, d)
    total : float
        Sum of all eigenvalues (the templates' total scatter), summed exactly.
    """
    mean, total = _mean_and_total(rows)
    limit = min(len(rows), rows.n_features)
    n_probes = min(limit, FIRST_PROBES)
    while True:
        evals, comps = _leading(rows, mean, n_probes, seed)
        # The last few of l directions are the least accurate: judge on the others.
        trusted = evals[:max(1, n_probes - OVERSAMPLE)] if n_probes < limit else evals
        if n_probes >= limit or enough(trusted, total):
            break
        n_probes = min(limit, 2 * n_probes)
    keep = evals > (evals[0] * 1e-10 if evals.size and evals[0] > 0 else np.inf)
    return mean, evals[keep][:trusted.size], comps[keep][:trusted.size], total
