"""``make demo`` runs the core pipeline end to end and its answers are right."""

from eigenmotion.core import MotionDatabase
from eigenmotion.demo import UNKNOWN_MOTION, run_demo


def test_demo_end_to_end(tmp_path):
    result = run_demo(out_dir=tmp_path, seed=3, per_motion=6)
    assert result.database_path.exists()
    with MotionDatabase.load(result.database_path) as db:
        assert UNKNOWN_MOTION not in db.motions and len(db.motions) == 6
    rows = {r[0]: r[1:] for r in result.rows}
    known = [v for m, v in rows.items() if m not in (UNKNOWN_MOTION, "(standing still)")]
    assert sum(v[1] for v in known) / sum(v[0] for v in known) >= 0.8
    assert rows["(standing still)"] == (1, 1, 0, 0)
    assert rows[UNKNOWN_MOTION][1] == 0  # never answered as itself: it is not in the database
    assert result.summary["entries"] == 6 * 12 * 2
