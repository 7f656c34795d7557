"""`flc-blocks reproduce`: every file written, every number finite, the same
files twice, bad arguments rejected with exit status 2."""

import csv
import importlib
import math
import subprocess
import sys

import pytest

from flc_blocks import cli

rp = importlib.import_module("flc_blocks.reproduce")   # not fb.reproduce,
#                                                        the function

FIGURES = sorted(rp.FIGURES)


def _numbers(path):
    """Every non-empty cell of a CSV that is not a word, as a float."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert rows, f"{path.name} has no rows"
    values = []
    for row in rows:
        for key, cell in row.items():
            if key in ("controller", "segment", "realization", "command"):
                continue
            if cell != "":
                values.append((key, float(cell)))
    return rows, values


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("quick") / "results"
    assert cli.main(["reproduce", "--quick", "--out", str(out),
                     "--no-progress"]) == 0
    return out


def test_every_file_and_finite_numbers(quick):
    names = {p.name for p in quick.iterdir()}
    assert set(FIGURES + rp.OUTPUT_FILES) == names
    for name in FIGURES:
        assert (quick / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("metrics.csv", "table1.csv", "sldo_grid.csv",
                 "bandwidth_noise.csv"):
        rows, values = _numbers(quick / name)
        bad = [(k, v) for k, v in values
               if not (math.isfinite(v) or (k == "snr_db" and v == math.inf))]
        assert not bad, f"{name}: non-finite {bad}"
    rows, _ = _numbers(quick / "metrics.csv")
    assert len(rows) == 4 * 3                   # controllers x segments
    assert all(r["rms_est_error"] == "" for r in rows
               if r["controller"] in ("FLC", "FLC-I"))
    assert all(r["rms_est_error"] != "" for r in rows
               if r["controller"] in ("FLC-BNDO", "FLC-SLDO"))
    rows, _ = _numbers(quick / "table1.csv")
    assert [float(r["snr_db"]) for r in rows] == [20.0, 40.0, 80.0]
    assert [float(r["paper_type2"]) for r in rows] == [0.5542, 0.0129, 0.0016]
    assert all(int(r["seeds"]) == 2 for r in rows)
    report = (quick / "REPORT.md").read_text()
    for head in ("## Claims", "## FLC-SLDO's numbers (issue 3)",
                 "## Table 1", "## Derivative bandwidth against noise"):
        assert head in report


def test_grid_row_is_the_headline(quick):
    """The grid's row of the default settings is the main run's FLC-SLDO:
    the same simulation, so the same numbers to the CSV's 8 digits."""
    grid, _ = _numbers(quick / "sldo_grid.csv")
    assert len(grid) == 18
    own = [r for r in grid if r["command"] == "flc-blocks reproduce"]
    assert len(own) == 1
    metrics, _ = _numbers(quick / "metrics.csv")
    step = [r for r in metrics if r["controller"] == "FLC-SLDO"][1]
    assert float(own[0]["peak_x1_step"]) == pytest.approx(
        float(step["peak_abs_x1"]), rel=1e-7)
    assert float(own[0]["x1_at_t2"]) == pytest.approx(
        float(step["x1_end"]), rel=1e-7)


def test_deterministic(quick, tmp_path):
    """A second run, through `python -m flc_blocks`, writes the same tables
    byte for byte (fixed seeds)."""
    out = tmp_path / "again"
    done = subprocess.run([sys.executable, "-m", "flc_blocks", "reproduce",
                           "--quick", "--out", str(out)],
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr
    assert "claims hold" in done.stdout
    for name in rp.OUTPUT_FILES:
        assert (out / name).read_text() == (quick / name).read_text(), name


def test_existing_folder_not_a_reproduction(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    assert cli.main(["reproduce", "--quick", "--out", str(tmp_path),
                     "--no-progress"]) == 1
    assert [p.name for p in tmp_path.iterdir()] == ["mine.txt"]


@pytest.mark.parametrize("args, message", [
    ([], "--out"),
    (["--out", "x", "--set", "alpha"], "NAME=VALUE"),
    (["--out", "x", "--set", "nope=1"], "NAME=VALUE"),
    (["--out", "x", "--set", "alpha=-1"], "alpha"),
    (["--out", "x", "--seeds", "1"], "seeds"),
    (["--out", "x", "--snr", "20,loud"], "--snr"),
    (["--out", "x", "--dt", "-0.1"], "--dt"),
    (["--out", "x", "--sampled"], "sampled"),
    (["--out", "x", "--controllers", "flc,pid"], "controllers"),
])
def test_bad_arguments_exit_2(args, message, capsys, tmp_path):
    assert cli.main(["reproduce"] + args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_study_checks_and_commands():
    s = rp.Study(dt=1e-3, sampled=True, params={"alpha": 0.4})
    assert s.command() == "flc-blocks reproduce --dt 0.001 --sampled " \
                          "--set alpha=0.4"
    assert s.segments == [(0.0, 20.0), (20.0, 40.0), (40.0, 60.0)]
    assert s.late == (45.0, 60.0)
    with pytest.raises(ValueError, match="unknown parameter"):
        rp.Study(params={"gain": 1.0})
    with pytest.raises(ValueError, match="whole number"):
        rp.Study(t_end=1.0005, dt=1e-3)
