"""The output folder is never a casualty: a folder with files no
reproduction wrote is refused (rc 2, one line naming them, unchanged); an
earlier reproduction's files, as its manifest lists them, are replaced; a
run that fails or is stopped (SIGINT, SIGTERM, a real process) leaves the
target exactly as it was and nothing beside it."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flc_blocks import cli
from flc_blocks.reproduce.folder import check_out, foreign_files, staged
from flc_blocks.reproduce.manifest import read_manifest, write_manifest

ROOT = Path(__file__).resolve().parent.parent


def _snapshot(folder):
    """Every entry under ``folder`` (hidden ones too) with its bytes."""
    return {str(p.relative_to(folder)): (p.read_bytes() if p.is_file()
                                         else None)
            for p in sorted(folder.rglob("*"))}


def _earlier(folder):
    """A folder as an earlier reproduction leaves it: files and their
    manifest."""
    folder.mkdir(parents=True)
    (folder / "REPORT.md").write_text("# an earlier report\n")
    (folder / "table1.csv").write_text("snr_db\n20\n")
    write_manifest(folder, {"version": "0"})
    return folder


def test_notes_beside_a_report_are_refused(tmp_path, capsys):
    """The issue's case: notes.txt and a REPORT.md, no manifest."""
    out = tmp_path / "that_folder"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "REPORT.md").write_text("# mine too")
    before = _snapshot(tmp_path)
    assert cli.main(["reproduce", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "REPORT.md, notes.txt" in err[0]
    assert _snapshot(tmp_path) == before


def test_only_what_the_manifest_lists_counts_as_ours(tmp_path):
    out = _earlier(tmp_path / "r")
    assert foreign_files(out) == []
    check_out(out)
    (out / "notes.txt").write_text("mine")
    (out / "sub").mkdir()
    assert foreign_files(out) == ["notes.txt", "sub/"]
    (out / "notes.txt").unlink()
    (out / "sub").rmdir()
    (out / "REPORT.md").write_text("# edited by hand\n")
    assert foreign_files(out) == ["REPORT.md (changed since)"]
    with pytest.raises(ValueError, match=r"REPORT.md \(changed since\)"):
        check_out(out)
    (out / "manifest.json").write_text("not json")
    assert read_manifest(out) is None
    assert "manifest.json" in foreign_files(out)


def test_a_finished_run_replaces_the_earlier_one(tmp_path):
    out = _earlier(tmp_path / "r")
    with staged(out) as tmp:
        (tmp / "REPORT.md").write_text("# new\n")
        write_manifest(tmp, {"version": "1"})
    assert sorted(p.name for p in out.iterdir()) == ["REPORT.md",
                                                     "manifest.json"]
    assert (out / "REPORT.md").read_text() == "# new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r"]    # nothing left


@pytest.mark.parametrize("stop", [KeyboardInterrupt, RuntimeError])
def test_a_stopped_or_failed_run_leaves_the_target(tmp_path, stop):
    out = _earlier(tmp_path / "r")
    before = _snapshot(tmp_path)
    with pytest.raises(stop):
        with staged(out) as tmp:
            (tmp / "REPORT.md").write_text("# half")
            raise stop()
    assert _snapshot(tmp_path) == before
    new = tmp_path / "a" / "b" / "results"           # parents made, removed
    with pytest.raises(stop):
        with staged(new) as tmp:
            raise stop()
    assert _snapshot(tmp_path) == before


def test_a_file_added_during_the_run_is_kept(tmp_path):
    out = _earlier(tmp_path / "r")
    with pytest.raises(OSError, match="during the run: notes.txt;"):
        with staged(out) as tmp:
            (tmp / "REPORT.md").write_text("# new\n")
            (out / "notes.txt").write_text("mine")
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "REPORT.md").read_text() == "# an earlier report\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r"]


def _start(out, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), MPLBACKEND="Agg")
    return subprocess.Popen(
        [sys.executable, "-m", "flc_blocks", "reproduce", "--quick",
         "--out", str(out)], cwd=cwd, env=env, stderr=subprocess.PIPE,
        stdout=subprocess.PIPE, text=True)


def _kill_at(proc, words, sig):
    """Send ``sig`` when a line of stderr has ``words``; stderr (the lines
    before, then the rest) and the exit status."""
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if words in line:
            time.sleep(0.2)
            proc.send_signal(sig)
            break
    else:
        proc.wait()
        raise AssertionError("".join(seen))
    rest = proc.stderr.read()
    return seen, rest, proc.wait(timeout=300)


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130),
                                       (signal.SIGTERM, 143)])
def test_a_real_run_killed_half_way(tmp_path, sig, code):
    """A reproduction stopped at its second stage: one line, status 130
    (Ctrl-C) or 143 (SIGTERM), the earlier reproduction byte for byte as
    it was, no hidden folder left beside it."""
    out = _earlier(tmp_path / "r")
    before = _snapshot(tmp_path)
    seen, rest, rc = _kill_at(_start(out, tmp_path), "FLC-SLDO grid", sig)
    assert rc == code, rest
    assert seen[0].startswith("flc-blocks reproduce: ") and \
        " runs of 3 s; " in seen[0]           # before the first run
    assert rest.strip().splitlines()[-1] == \
        "flc-blocks: interrupted; nothing written"
    assert rest.count("interrupted") == 1 and "Traceback" not in rest
    assert _snapshot(tmp_path) == before


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_real_run_killed_while_writing(tmp_path, sig):
    """Stopped while it writes its figures and tables (inside the staged
    folder): the target is as it was; a missing target stays missing."""
    out = _earlier(tmp_path / "r")
    before = _snapshot(tmp_path)
    _, rest, rc = _kill_at(_start(out, tmp_path), "writing figures", sig)
    assert rc in (130, 143) and "interrupted" in rest
    assert _snapshot(tmp_path) == before
    new = tmp_path / "new" / "results"
    _, rest, rc = _kill_at(_start(new, tmp_path), "writing figures", sig)
    assert rc in (130, 143) and not (tmp_path / "new").exists()
