"""Template rows that need not fit in memory: float16, read back a block at a time.

A database keeps every entry's template (float16, 18 KB each with the default
template) so that its eigenspace can be refit. A long labelled take makes
thousands of them: ten minutes of footage is ~6,700 windows, 124 MB as
float16 and 250 MB as float32, and a fit that holds them in float64 (and
their centred copy, and their Gram matrix) needed 3.7 GB. So templates are
collected in :class:`TemplateRows`: in memory while small, spilled to an
anonymous temporary file (deleted by the system when it is closed or the
process ends) beyond :data:`SPILL_BYTES`, and every pass over them — the
mean, the streamed eigenspace fit, the projection, the database write — reads
one block of :data:`BLOCK_ROWS` rows at a time.
"""

import tempfile

import numpy as np

from ..errors import InputError

__all__ = ["BLOCK_ROWS", "SPILL_BYTES", "TemplateRows", "TemplateRowsWriter"]

BLOCK_ROWS = 256
SPILL_BYTES = 32 << 20
_F16 = np.dtype("<f2")


class _Spill:
    """Rows appended to an anonymous temporary file."""

    def __init__(self, n_features):
        self.file = tempfile.TemporaryFile(prefix="eigenmotion-templates-")
        self.n_features, self.n_rows = n_features, 0

    def append(self, rows):
        self.file.seek(0, 2)
        self.file.write(np.ascontiguousarray(rows, dtype=_F16).tobytes())
        self.n_rows += rows.shape[0]

    def read(self, start, stop):
        row_bytes = self.n_features * _F16.itemsize
        self.file.seek(start * row_bytes)
        data = self.file.read((stop - start) * row_bytes)
        return np.frombuffer(data, dtype=_F16).reshape(stop - start, self.n_features)


class TemplateRows:
    """A read-only sequence of float16 template rows made of parts (arrays or spills).

    Parameters
    ----------
    n_features : int
    parts : sequence of ndarray of float16 (n_i, n_features) or spill files
    """

    def __init__(self, n_features, parts=()):
        self.n_features = int(n_features)
        self._parts = [p for p in parts if _rows_of(p)]

    @classmethod
    def of(cls, array):
        """Rows of an in-memory array, shape (n, n_features): float16 and float32 kept as
        they are (a fit of float32 rows is the fit of those very values), others float32."""
        array = np.asarray(array)
        if array.ndim != 2:
            raise InputError(f"templates must be a 2-D array, got shape {array.shape}")
        dtype = array.dtype if array.dtype in (_F16, np.dtype(np.float32)) else np.float32
        return cls(array.shape[1], [np.ascontiguousarray(array, dtype=dtype)])

    def __len__(self):
        return sum(_rows_of(p) for p in self._parts)

    @property
    def parts(self):
        """The arrays and files the rows are read from, in order."""
        return tuple(self._parts)

    @property
    def shape(self):
        return (len(self), self.n_features)

    @property
    def nbytes(self):
        """Bytes of the rows as float16 (as a database stores them)."""
        return len(self) * self.n_features * _F16.itemsize

    def as_float16(self):
        """The same rows with every in-memory part rounded to float16 (as a database stores
        them: a refit of an unsaved database then equals a refit of the saved file)."""
        return TemplateRows(self.n_features, [
            np.ascontiguousarray(p, dtype=_F16) if isinstance(p, np.ndarray) else p
            for p in self._parts])

    def __add__(self, other):
        if other.n_features != self.n_features:
            raise InputError(f"templates of {other.n_features} features added to rows of "
                             f"{self.n_features}")
        return TemplateRows(self.n_features, self._parts + other._parts)

    def blocks(self, rows=BLOCK_ROWS, dtype=np.float32):
        """Yield consecutive blocks of at most ``rows`` rows, as ``dtype`` arrays."""
        for part in self._parts:
            n = _rows_of(part)
            for start in range(0, n, rows):
                stop = min(n, start + rows)
                yield _read(part, start, stop).astype(dtype)

    def slice(self, start, stop, dtype=np.float32):
        """Rows ``start`` to ``stop`` (exclusive) as one ``dtype`` array."""
        out, offset = [], 0
        for part in self._parts:
            n = _rows_of(part)
            lo, hi = max(start - offset, 0), min(stop - offset, n)
            if lo < hi:
                out.append(_read(part, lo, hi).astype(dtype))
            offset += n
        return np.concatenate(out) if out else np.empty((0, self.n_features), dtype=dtype)

    def to_array(self, dtype=np.float32):
        """All rows in one in-memory array (for rows known to be few)."""
        if not self._parts:
            return np.empty((0, self.n_features), dtype=dtype)
        return np.concatenate(list(self.blocks(dtype=dtype)))

    def head(self, n):
        """The first ``n`` rows; in-memory (and memory-mapped) parts are sliced, not copied."""
        parts, left = [], int(n)
        for part in self._parts:
            if left <= 0:
                break
            rows = _rows_of(part)
            if rows <= left:
                parts.append(part)
            elif isinstance(part, np.ndarray):
                parts.append(part[:left])
            else:
                parts += TemplateRows(self.n_features, [part]).take(np.arange(left))._parts
            left -= rows
        return TemplateRows(self.n_features, parts)

    def take(self, keep):
        """The rows at the sorted indices ``keep``, as new rows (spilled when large).

        Only blocks that hold a kept row are read (a sample of a file's rows reads a
        little of it), and of an in-memory or memory-mapped part only the kept rows."""
        keep = np.asarray(keep, dtype=np.int64)
        writer = TemplateRowsWriter(self.n_features)
        offset = 0
        for part in self._parts:
            n = _rows_of(part)
            for start in range(0, n, BLOCK_ROWS):
                stop = min(n, start + BLOCK_ROWS)
                lo, hi = np.searchsorted(keep, (offset + start, offset + stop))
                if lo == hi:
                    continue
                rows = keep[lo:hi] - offset - start
                block = part[start:stop][rows] if isinstance(part, np.ndarray) \
                    else part.read(start, stop)[rows]
                writer.append(block.astype(_F16))
            offset += n
        return writer.finish()


def _read(part, start, stop):
    """Rows start:stop of one part: an array (or memory map), or a file that reads them."""
    return part[start:stop] if isinstance(part, np.ndarray) else part.read(start, stop)


def _rows_of(part):
    return part.shape[0] if isinstance(part, np.ndarray) else part.n_rows


class TemplateRowsWriter:
    """Collects template rows in memory (float32, as given), then in a temporary file
    (float16, as a database stores them) once they pass ``spill_bytes``."""

    def __init__(self, n_features, spill_bytes=SPILL_BYTES):
        self.n_features = int(n_features)
        self.spill_bytes = spill_bytes
        self._memory, self._memory_bytes, self._spill = [], 0, None

    def append(self, rows):
        """Add rows, shape (m, n_features) or (n_features,)."""
        rows = np.asarray(rows, dtype=np.float32)
        rows = rows[None] if rows.ndim == 1 else rows
        if rows.ndim != 2 or rows.shape[1] != self.n_features:
            raise InputError(f"template rows of shape {rows.shape}, expected "
                             f"(m, {self.n_features})")
        if self._spill is None and self._memory_bytes + rows.nbytes > self.spill_bytes:
            self._spill = _Spill(self.n_features)
            for held in self._memory:
                self._spill.append(held)
            self._memory = []
        if self._spill is not None:
            self._spill.append(rows)
        else:
            self._memory.append(rows.copy())
            self._memory_bytes += rows.nbytes

    def finish(self):
        """The rows collected, as :class:`TemplateRows`."""
        if self._spill is not None:
            return TemplateRows(self.n_features, [self._spill])
        if not self._memory:
            return TemplateRows(self.n_features)
        return TemplateRows(self.n_features, [np.concatenate(self._memory)])
