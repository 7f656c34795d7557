"""Progress that tells the truth: the total is fixed before the first run
and never changes, the count is what was done (never clamped), stage names
are whole, the time left counts compiling apart from running; the estimate
before a run comes from this machine's last one."""

import io
import sys

import pytest

from flc_blocks.reproduce import Study
from flc_blocks.reproduce.progress import Progress, estimate, record

LONG = "compiling flc program (2 states; once, cached) and a long tail"


@pytest.mark.parametrize("tqdm", [True, False])
def test_bar_counts_what_is_done_names_whole(tqdm, monkeypatch):
    """The total is fixed; the count is the runs done, never clamped, so a
    plan that drifts from the runs shows (11/10)."""
    if not tqdm:
        monkeypatch.setitem(sys.modules, "tqdm", None)   # the plain bar
    else:
        pytest.importorskip("tqdm")
    out = io.StringIO()
    p = Progress(10, mode="bar", stream=out)
    p.stage(LONG)
    p.advance(4)
    p.skip(2)                              # a diverged run's noise runs
    p.advance(4)
    assert (p.done, p.skipped, p.total) == (8, 2, 10)
    p.advance(1)
    assert p.done + p.skipped == 11
    p.close()
    text = out.getvalue()
    assert LONG in text
    if not tqdm:
        assert "10/10" in text and "11/10" in text


def test_time_left_counts_compiling_apart():
    """The time left: the pace of the runs of programs used before, times
    the runs left, plus the mean first use of a program (its time beyond
    that pace) times the programs not used yet.  Hand-computed: pace
    1 s / 2 runs = 0.5 s; program "a" first used by 2 runs in 4 s, 3 s of
    it beyond the pace; 6 runs and 2 programs left: 0.5 * 6 + 3 * 2 = 9."""
    out = io.StringIO()
    p = Progress(10, mode="lines", stream=out, programs={"a", "b", "c"})
    p.stage("first")
    assert p.left() is None and "left" not in out.getvalue()
    p.timed(1.0, 2)
    p.advance(2)
    p.timed(4.0, 2, program="a")
    p.advance(2)
    assert p.left() == pytest.approx(9.0)
    p.stage("second")
    p.note("compiled the flc program (2 states) in 3.0 s")
    lines = out.getvalue().splitlines()
    assert lines[0].endswith("] first") and "left] second" in lines[1]
    assert lines[2].endswith("compiled the flc program (2 states) in 3.0 s")


def test_estimate_from_the_last_run_here(tmp_path, monkeypatch):
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    s = Study.quick()
    assert estimate(s, 100) is None          # nothing timed yet
    record(s, 100, 30.0)                     # 0.1 s per simulated second
    assert estimate(s, 200) == pytest.approx(60.0)
    assert estimate(Study.quick(dt=0.001), 200) is None   # another one
