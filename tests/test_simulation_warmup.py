"""`flc_blocks.simulation.warmup` and ``flc-blocks warmup``: programs
compiled ahead into the disk cache, loaded by a later first run."""

import pytest

import flc_blocks as fb
from flc_blocks.cli import main
from flc_blocks.simulation import programs, program_info
from flc_blocks.simulation.warmup import warmup
from conftest import DT

pytest.importorskip("numba")


def test_warmup_puts_the_fused_program_on_disk(tmp_path, monkeypatch):
    """After `warmup` a new process's first run loads the fused program
    from the disk cache instead of compiling it; each program reported
    before and after its compile."""
    monkeypatch.setenv("FLC_BLOCKS_CACHE", str(tmp_path))
    monkeypatch.setattr(programs, "PROGRAMS", {})
    loop = fb.sample(fb.closed_loop("flc"), DT)
    programs.forget(loop)
    lines = []
    done = warmup([loop, loop], tables=False, report=lines.append)
    assert [(name, origin) for name, origin, _ in done] == \
        [("flc", "compiled"), ("flc", "compiled")]  # one program, kept
    assert lines[0] == "[1/2] flc: compiling ..."
    assert lines[1].startswith("[1/2] flc: compiled, ")
    assert list(tmp_path.glob("fused_*.ready"))
    monkeypatch.setattr(programs, "PROGRAMS", {})
    programs.forget(loop)                          # a "new process"
    info = program_info(loop)
    assert (info["tier"], info["origin"]) == ("fused", "disk cache")


def test_warmup_command_rejects_a_bad_dt(capsys):
    assert main(["warmup", "--dt", "0.7"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("flc-blocks warmup: error: ") and "--dt: " in err
