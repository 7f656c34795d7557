"""The command line's argument checks: every bad argument exits 2 with one
line naming it, prints no traceback, writes nothing, and does so before any
heavy import (within 2 s, a subprocess each); --version; clean paths."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flc_blocks import cli

ROOT = Path(__file__).resolve().parent.parent


def _run(args, cwd, timeout=60):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "flc_blocks"] + args,
                          cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    return done, time.perf_counter() - start


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.fixture
def place(tmp_path):
    """A folder with a file and a non-reproduction subfolder."""
    (tmp_path / "afile").write_text("keep")
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep")
    return tmp_path


BAD = [
    (["reproduce", "--seed", "-1", "--out", "x"], "--seed"),
    (["reproduce", "--seed", "1.5", "--out", "x"], "--seed"),
    (["reproduce", "--out", "/proc/nope"], "--out"),
    (["reproduce", "--out", "afile"], "--out"),
    (["reproduce", "--out", "afile/sub"], "--out"),
    (["reproduce", "--out", "mine"], "--out"),
    (["reproduce", "--out", "x", "--snr", "20,inf"], "--snr"),
    (["reproduce", "--out", "x", "--snr", "nan"], "--snr"),
    (["reproduce", "--out", "x", "--snr", "20,loud"], "--snr"),
    (["reproduce", "--out", "x", "--snr", "20,20"], "--snr"),
    (["reproduce", "--out", "x", "--seeds", "1"], "--seeds"),
    (["reproduce", "--out", "x", "--study-seeds", "1"], "--study-seeds"),
    (["reproduce", "--out", "x", "--dt", "-0.1"], "--dt"),
    (["reproduce", "--out", "x", "--dt", "0.0007"],
     "--dt: 0.0007 s is not a whole number of steps in the 60 s horizon; "
     "values that divide it: 0.0004, 0.0005, 0.0008, 0.001"),
    (["reproduce", "--out", "x", "--quick", "--dt", "0.1"],
     "--dt: must be in [0.0001, 0.05] s (at least 60 steps) in the 3 s "
     "horizon; values that divide it: 0.04, 0.05"),
    (["reproduce", "--out", "x", "--dt", "1e-5"], "[0.0001, 1]"),
    (["reproduce", "--out", "x", "--seeds", "100000"], "[2, 1000]"),
    (["reproduce", "--out", "x", "--study-seeds", "201"], "[2, 200]"),
    (["reproduce", "--out", "x", "--seed", str(2 ** 32)], "--seed"),
    (["reproduce", "--out", "x", "--snr", "-1000"], "[-10, 300]"),
    (["reproduce", "--out", "x", "--snr", "20,301"], "[-10, 300]"),
    (["reproduce", "--out", "x", "--dt", "5"], "--dt"),
    (["reproduce", "--out", "x", "--sampled"], "sampled"),
    (["reproduce", "--out", "x", "--controllers", "flc,pid"],
     "--controllers"),
    (["reproduce", "--out", "x", "--set", "alpha"], "NAME=VALUE"),
    (["reproduce", "--out", "x", "--set", "nope=1"], "NAME=VALUE"),
    (["reproduce", "--out", "x", "--set", "alpha=-1"], "alpha"),
    (["reproduce", "--out", "x", "--set", "n_mf=0,3"], "n_mf"),
    (["reproduce", "--out", "x", "--set", "innovation=magic"], "innovation"),
    (["reproduce", "--out", "x", "--set", "derivative=spline"], "derivative"),
    (["reproduce", "--out", "x", "--set", "L=30"], "L tunes another"),
    (["reproduce", "--out", "x", "--set", "derivative=hodo", "--set",
      "wf=20"], "wf tunes another"),
    (["reproduce", "--out", "x", "--set", "derivative=hodo", "--set",
      "zeta=1"], "zeta tunes another"),
    (["reproduce", "--out", "x", "--set", "derivative=levant", "--set",
      "L=-3"], "L: must be positive"),
    (["reproduce", "--out", "x", "--input-hold", "cubic"], "--input-hold"),
    (["reproduce"], "--out"),
    ([], "reproduce"),
]


@pytest.mark.parametrize("args, word", BAD, ids=[" ".join(a) or "none"
                                                 for a, _ in BAD])
def test_bad_argument(args, word, place):
    before = _tree(place)
    done, seconds = _run(args, place)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr and done.stdout == ""
    assert word in lines[0]
    assert _tree(place) == before                # nothing written
    assert seconds < 2.0, f"{seconds:.2f} s"


def test_negative_snr_is_accepted(place):
    """A negative SNR (more noise power than signal) is a study the
    reproduction can run: it is not refused (the run itself is checked in
    tests/test_reproduce.py, claims kept)."""
    from flc_blocks.cli import _parser, _study
    args = _parser().parse_args(["reproduce", "--out", "x", "--snr=-5,20"])
    assert _study(args).snr == (-5.0, 20.0)


def test_version():
    done, _ = _run(["--version"], ROOT)
    import flc_blocks
    assert done.returncode == 0
    assert done.stdout.strip() == f"flc-blocks {flc_blocks.__version__}"
    toml = (ROOT / "pyproject.toml").read_text()
    assert f'version = "{flc_blocks.__version__}"' in toml


def test_import_is_light():
    """`import flc_blocks` loads no python-control, scipy or matplotlib
    until a block or a simulation is used."""
    code = ("import sys, flc_blocks; print(sorted(m for m in ('control', "
            "'scipy', 'matplotlib', 'numba') if m in sys.modules)); "
            "flc_blocks.closed_loop; print('control' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)
    assert done.stdout.split("\n")[:2] == ["[]", "True"], done.stderr


def test_old_gain_spelling(place):
    """--set l=5,0 still works, as l1=5, l2=0."""
    from flc_blocks.cli import _parser, _study
    args = _parser().parse_args(["reproduce", "--out", "x",
                                 "--set", "l=6,0.5"])
    assert _study(args).params == {"l1": 6.0, "l2": 0.5}


@pytest.mark.slow
def test_clean_paths_and_permissions(tmp_path):
    """A quick run into a new nested folder: mode as any folder the user
    makes (umask), the final line's path without a doubled slash."""
    out = tmp_path / "a" / "results"
    done, _ = _run(["reproduce", "--quick", "--input-hold", "linear",
                    "--out", f"{out}/"], tmp_path,
                   timeout=900)     # a whole quick run, compiling if cold
    assert done.returncode == 0, done.stderr
    assert f"(see {out}/REPORT.md)" in done.stdout and "//" not in \
        done.stdout
    umask = os.umask(0)
    os.umask(umask)
    assert (out.stat().st_mode & 0o777) == 0o777 & ~umask
    first = done.stderr.splitlines()[0]      # before the runs: how many
    from flc_blocks.reproduce import Study
    from flc_blocks.reproduce.pipeline import planned_runs
    planned = planned_runs(Study.quick(input_hold="linear"))
    assert first.startswith(f"flc-blocks reproduce: {planned} runs of 3 s")
    assert "] Table 1, type-1 learner\n" in done.stderr  # not a tty
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]


def test_levant_from_the_command_line_is_the_python_option():
    """--set derivative=levant --set L=30 builds the loop the Python option
    builds, controller('flc-sldo', front=levant_differentiator()) with L =
    30: the same x1 bit for bit; the choices are the blocks' own list."""
    import numpy as np
    import flc_blocks as fb
    from flc_blocks.cli import _parser, _study
    from flc_blocks.reproduce.study import OTHER_TUNING, check_setting
    from flc_blocks.sldo_options import DERIVATIVES
    args = _parser().parse_args(["reproduce", "--out", "x", "--set",
                                 "derivative=levant", "--set", "L=30"])
    study = _study(args)
    ours = study.loop("flc-sldo")
    python = fb.closed_loop(fb.controller(
        "flc-sldo", front=fb.levant_differentiator(params={"L": 30.0})))
    T = fb.paper_time(2.0, 0.001)
    d = fb.step(T, 1.0, 0.5)
    x1 = [fb.simulate(lp, T, d, study.x0(lp)).outputs["x1"]
          for lp in (ours, python)]
    assert np.array_equal(*x1) and np.all(np.isfinite(x1[0]))
    assert set(OTHER_TUNING) == set(DERIVATIVES)
    for name in DERIVATIVES:
        check_setting("derivative", name)


@pytest.mark.parametrize("error, code", [(KeyboardInterrupt, 130),
                                         (cli._Terminated, 143)])
def test_an_interrupt_a_c_callback_swallows_is_delivered_again(
        monkeypatch, capsys, error, code):
    """Ctrl-C or SIGTERM while numba compiles lands in one of llvmlite's
    ctypes callbacks, which print and drop the exception: the run must
    still stop with the one line and its status, no traceback.  A real
    ctypes callback raising the interrupt, then Python work for up to
    2 s."""
    import ctypes

    def swallowed():
        raise error()

    def run(argv):
        ctypes.CFUNCTYPE(None)(swallowed)()       # printed and dropped
        for _ in range(200):                      # the run goes on
            time.sleep(0.01)
        return 0

    monkeypatch.setattr(cli, "_main", run)
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)
    assert cli.main(["reproduce"]) == code
    err = capsys.readouterr().err
    assert err == "flc-blocks: interrupted; nothing written\n"
    assert not isinstance(sys.unraisablehook, cli._Redeliver)


def test_after_an_interrupt_only_compiler_finalizers_are_quiet():
    """Once a run is abandoned, the finalizer errors of llvmlite's and
    numba's half-built objects are dropped; any other goes to the hook."""
    seen = []
    quiet = cli._after_interrupt(seen.append)

    class Unraisable:
        def __init__(self, module):
            self.object = type("F", (), {"__module__": module})()

    for module in ("llvmlite.binding.passmanagers", "numba.core.codegen",
                   "flc_blocks.simulation", "builtins"):
        quiet(Unraisable(module))
    assert [u.object.__module__ for u in seen] == ["flc_blocks.simulation",
                                                   "builtins"]
