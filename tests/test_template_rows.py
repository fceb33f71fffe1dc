"""Templates beyond memory (issue 17): spilled rows read back whole, and a streamed
eigenspace fit that matches the exact one (the oracle) on the same templates."""

import numpy as np
import pytest

from eigenmotion.core import InputError
from eigenmotion.core.method.database import build_database
from eigenmotion.core.method.eigenspace import Eigenspace
from eigenmotion.core.method.template_rows import TemplateRows, TemplateRowsWriter


def test_rows_spill_to_a_file_and_read_back_the_same():
    rng = np.random.default_rng(0)
    X = rng.random((700, 96)).astype(np.float32)
    writer = TemplateRowsWriter(96, spill_bytes=10_000)
    for start in range(0, 700, 7):
        writer.append(X[start:start + 7])
    rows = writer.finish()
    assert rows.shape == (700, 96) and rows.nbytes == 700 * 96 * 2
    np.testing.assert_array_equal(rows.to_array(), X.astype(np.float16).astype(np.float32))
    assert all(b.shape[0] <= 256 for b in rows.blocks())
    keep = np.array([0, 5, 255, 256, 699])
    np.testing.assert_array_equal(rows.take(keep).to_array(), rows.to_array()[keep])
    both = TemplateRows.of(X[:3]) + rows
    assert both.shape == (703, 96)
    np.testing.assert_array_equal(both.to_array()[:3], X[:3])    # float32 kept in memory
    # Across parts, reading only the blocks that hold kept rows, rounded as stored.
    picked = [1, 2, 4, 300, 702]
    np.testing.assert_array_equal(both.take(picked).to_array(),
                                  both.to_array(np.float16)[picked].astype(np.float32))
    with pytest.raises(InputError, match=r"template rows of shape \(2, 5\), expected \(m, 96\)"):
        writer.append(np.zeros((2, 5)))
    with pytest.raises(InputError, match="templates of 5 features added to rows of 96"):
        rows + TemplateRows.of(np.zeros((1, 5)))


@pytest.mark.parametrize("n_components", [0.95, 12, None])
def test_the_streamed_fit_matches_the_exact_fit(synthetic_db_inputs, n_components):
    _, X, _ = synthetic_db_inputs
    rows = TemplateRows.of(X)
    exact = Eigenspace(n_components).fit_rows(rows)
    streamed = Eigenspace(n_components).fit_rows(rows, memory_bytes=0)
    assert streamed.n_components_ == exact.n_components_
    k = exact.n_components_
    np.testing.assert_allclose(streamed.mean_, exact.mean_, atol=1e-6)
    np.testing.assert_allclose(streamed.explained_variance_, exact.explained_variance_,
                               rtol=1e-3)
    cosines = np.linalg.svd(exact.components_ @ streamed.components_.T, compute_uv=False)
    assert cosines.min() > 0.999, cosines.min()        # the same subspace
    # The leading directions one by one, signs fixed the same way.
    lead = min(k, 5)
    np.testing.assert_allclose(streamed.components_[:lead], exact.components_[:lead], atol=1e-3)


def test_a_database_of_spilled_rows_equals_one_built_in_memory(synthetic_db_inputs, tmp_path):
    mt, X, entries = synthetic_db_inputs
    writer = TemplateRowsWriter(X.shape[1], spill_bytes=0)
    writer.append(X)
    spilled = build_database(writer.finish(), entries, template=mt, n_components=20)
    memory = build_database(X.astype(np.float16).astype(np.float32), entries, template=mt,
                            n_components=20)
    np.testing.assert_allclose(spilled.coordinates(), memory.coordinates(), atol=1e-5)
    path = spilled.save(tmp_path / "spilled.sqlite")
    from eigenmotion.core import MotionDatabase

    with MotionDatabase.load(path) as back:
        np.testing.assert_array_equal(back.templates.to_array(), spilled.templates.to_array())
        np.testing.assert_array_equal(back.coordinates(), spilled.coordinates())
