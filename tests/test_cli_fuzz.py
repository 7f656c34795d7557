"""The command line under generated argument lists (hypothesis): each list
either runs (status 0) or is refused with status 2 and one line on stderr,
no traceback, nothing on stdout; after a refusal the folders it names are
byte for byte as they were.

The runs are the command line's own (argument checks, the study, the
output folder, the manifest); the reproduction itself is replaced by a
short one: each of the study's loops simulated for 60 steps of its
realization, then its files written through the real staged folder and
manifest.  A whole --quick reproduction runs in tests/test_reproduce.py.
"""

import contextlib
import io
import json
import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, event, given, settings, \
    strategies as st

import flc_blocks as fb
from flc_blocks import cli
from flc_blocks.reproduce import pipeline, progress
from flc_blocks.reproduce.folder import staged
from flc_blocks.reproduce.manifest import provenance, write_manifest

VALUES = {
    "--seeds": ["2", "3", "1", "0", "-4", "1001", "100000", "2.5", "x"],
    "--study-seeds": ["2", "1", "201", "many"],
    "--seed": ["0", "7", "-1", str(2 ** 32), "1e3"],
    "--snr": ["20", "-10,40", "-1000", "20,20", "nan", "inf", "300",
              "301", "20,loud", ""],
    "--dt": ["continuous", "0", "0.001", "0.0005", "0.0007", "-0.1", "5",
             "1e-5", "0.05", "fast"],
    "--controllers": ["flc", "flc,flc-sldo", "flc,pid", "flc,flc", ""],
    "--input-hold": ["zoh", "linear", "cubic"],
    "--set": ["alpha=0.3", "alpha=-1", "alpha=nan", "k1=4", "l=6,0.5",
              "x0=1,1", "x0=1", "n_mf=2,2", "n_mf=0,3", "derivative=filter",
              "derivative=hodo", "derivative=spline", "wf=20", "wo=20",
              "derivative=levant", "L=30", "h=0",
              "innovation=bndo", "innovation=magic", "type2=False",
              "nope=1", "alpha", "=1"],
    "--out": ["PREV", "MINE", "FILE", "NEW", "NEW/deeper", "", "."],
}
FLAGS = ["--quick", "--sampled", "--progress", "--no-progress"]

#: Values that pass their own check (a list of them may still be refused
#: as a whole, e.g. --sampled without --dt, wf without derivative=filter).
GOOD = {"--seeds": ["2", "3"], "--study-seeds": ["2"], "--seed": ["0", "7"],
        "--snr": ["20", "-10,40", "300"], "--dt": ["continuous", "0.001"],
        "--controllers": ["flc", "flc,flc-sldo"],
        "--input-hold": ["zoh", "linear"],
        "--set": ["alpha=0.3", "k1=4", "l=6,0.5", "derivative=filter",
                  "wf=20", "wo=20", "innovation=bndo", "type2=False",
                  "n_mf=2,2", "derivative=levant", "L=30"]}


def _tokens(values, junk):
    options = [st.sampled_from(FLAGS).map(lambda f: [f]),
               st.sampled_from(sorted(values)).flatmap(
                   lambda k: st.sampled_from(values[k]).map(
                       lambda v: [k, v]))]
    if junk:
        options.append(st.text(alphabet="-=.,01azx", max_size=4).map(
            lambda t: [t]))
    return st.one_of(options)


def _arguments(values, junk, out):
    return st.tuples(st.lists(_tokens(values, junk), max_size=5), out).map(
        lambda p: ["reproduce"] + [a for t in p[0] for a in t] + p[1])


#: Anything, and lists of good values into a folder that may be written.
arguments = st.one_of(
    _arguments(VALUES, True, st.just([])),
    _arguments(GOOD, False, st.sampled_from(
        [["--out", "PREV"], ["--out", "NEW/deeper"], ["--out", "MINE"]])))


def _place(root):
    """An earlier reproduction PREV, a folder MINE with a user's file,
    and a file FILE."""
    prev = root / "PREV"
    prev.mkdir()
    (prev / "REPORT.md").write_text("# an earlier report\n")
    write_manifest(prev, {"version": "0"})
    (root / "MINE").mkdir()
    (root / "MINE" / "notes.txt").write_text("mine")
    (root / "FILE").write_text("a file")


def _snapshot(root):
    return {str(p.relative_to(root)): p.read_bytes() if p.is_file() else None
            for p in sorted(root.rglob("*"))}


def _short(out, study, progress=None, command=None, full_run=None):
    """The reproduction, short: each loop 60 steps, a file per loop."""
    T = fb.paper_time(60 * study.step, study.step)
    with staged(Path(out)) as tmp:
        for kind in study.controllers:
            loop = study.loop(kind)
            r = fb.simulate(loop, T, 0.0, study.x0(loop))
            (tmp / f"{kind}.json").write_text(json.dumps(
                r.outputs["x1"][-1:].tolist()))
        write_manifest(tmp, provenance(study, command))
    return {"files": [], "claims": [], "folder": Path(out)}


@pytest.fixture(scope="module")
def short_runs():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(pipeline, "reproduce", _short)
        mp.setattr(pipeline, "planned_runs", lambda study: 4)
        mp.setattr(progress, "record", lambda *a: None)   # not its timing
        yield


@contextlib.contextmanager
def _cwd(folder):
    here = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(here)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(args=arguments)
def test_generated_arguments_run_or_are_refused(args, tmp_path_factory,
                                                short_runs):
    root = tmp_path_factory.mktemp("fuzz")
    _place(root)
    args = [str(root / a) if a in VALUES["--out"][:5] else a for a in args]
    before = _snapshot(root)
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out), \
            _cwd(root):
        rc = cli.main(args)
    lines = err.getvalue().strip().splitlines()
    event(f"status {rc}")
    assert "Traceback" not in err.getvalue()
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("flc-blocks"), lines
        assert out.getvalue() == ""
        assert _snapshot(root) == before         # byte for byte
    else:
        assert rc == 0, err.getvalue()
        assert "--out" in args
        changed = {k for k in set(before) | set(_snapshot(root))
                   if before.get(k, 0) != _snapshot(root).get(k, 0)}
        assert not {k for k in changed if k.startswith(("MINE", "FILE"))}
        assert "wrote" in out.getvalue()
