"""The installed package works like the checkout: a wheel built from the
source tree and installed non-editable into a folder of its own finds the
committed full run's verdicts as package data, says in its manifest what
was installed, and (slow) its quick run's REPORT.md compares every claim
with the committed run."""

import csv
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "reproduction"


def _committed():
    with open(COMMITTED / "claims.csv", newline="") as f:
        return {(r["name"], r["claim"]): r["holds"]
                for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel (`pip wheel`, build isolation) installed with ``pip
    install --target`` into a fresh folder: no checkout, no editable
    finder in front of it."""
    tmp = tmp_path_factory.mktemp("install")
    built = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
         str(tmp / "wheel"), str(ROOT)], capture_output=True, text=True,
        timeout=600)
    if built.returncode and "No matching distribution" in built.stderr:
        pytest.skip("pip cannot fetch the build backend (setuptools>=77) "
                    "here: " + built.stderr.strip().splitlines()[-1])
    assert built.returncode == 0, built.stderr
    (wheel,) = (tmp / "wheel").glob("flc_blocks-*.whl")
    target = tmp / "site"
    done = subprocess.run(
        [sys.executable, "-m", "pip", "install", "--no-deps", "-q",
         "--target", str(target), str(wheel)], capture_output=True,
        text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    env = dict(os.environ, PYTHONPATH=str(target), MPLBACKEND="Agg")
    return wheel, target, env, tmp


def _python(code, env, cwd):
    done = subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_wheel_ships_the_committed_verdicts(installed):
    """The wheel holds the verdicts file, equal to the source's; from the
    install (run outside the checkout) the package, its verdicts file and
    the manifest's ``installed`` entry all point into the install, with its
    version; the verdicts are the committed run's."""
    wheel, target, env, tmp = installed
    inside = "flc_blocks/reproduce/full_run_claims.csv"
    with zipfile.ZipFile(wheel) as z:
        assert z.read(inside) == (ROOT / inside).read_bytes()
    got = _python(
        "import json, flc_blocks as fb\n"
        "from flc_blocks.reproduce.summary import COMMITTED, "
        "full_run_verdicts\n"
        "from flc_blocks.reproduce.manifest import provenance\n"
        "p = provenance(fb.Study.quick())\n"
        "print(json.dumps({'package': fb.__file__, 'verdicts': str(COMMITTED),"
        " 'claims': [[n, c, v] for (n, c), v in full_run_verdicts().items()],"
        " 'git': p['git'], 'installed': p['installed'],"
        " 'version': fb.__version__}))", env, tmp)
    for key in ("package", "verdicts"):
        assert Path(got[key]).is_relative_to(target), key
    assert {(n, c): v for n, c, v in got["claims"]} == _committed()
    assert got["git"] is None
    assert got["installed"]["version"] == got["version"]
    assert Path(got["installed"]["location"]) == target / "flc_blocks"
    assert got["installed"]["from"]["url"].endswith(wheel.name)


@pytest.mark.slow
def test_quick_report_from_the_install_compares_with_the_committed_run(
        installed):
    """``flc-blocks reproduce --quick`` from the install: REPORT.md marks
    every paper's claim "same" or "differs" from the committed full run
    (none "not in the full run"), each mark the comparison of the quick
    run's claims.csv with docs/reproduction/claims.csv."""
    _, target, env, tmp = installed
    out = tmp / "quick"
    done = subprocess.run([sys.executable, "-m", "flc_blocks", "reproduce",
                           "--quick", "--no-progress", "--out", str(out)],
                          env=env, cwd=tmp, capture_output=True, text=True,
                          timeout=1800)
    assert done.returncode == 0, done.stderr
    report = (out / "REPORT.md").read_text()
    assert "not in the full run" not in report
    full = _committed()
    with open(out / "claims.csv", newline="") as f:
        paper = [r for r in csv.DictReader(f) if r["source"] == "paper"]
    for r in paper:
        v = full[r["name"], r["claim"]]
        mark = "same" if v == r["holds"] else f"**differs: {v}**"
        claim = r["claim"].replace("|", "\\|")       # as the table has it
        row = next(line for line in report.splitlines()
                   if line.startswith(f"| {claim} |"))
        assert row.rstrip().endswith(f"| {mark} |"), row
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["git"] is None
    assert Path(manifest["installed"]["location"]) == target / "flc_blocks"
