"""Every example runs headless and saves its figure."""

import runpy
import sys
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_runs(path, monkeypatch, tmp_path):
    monkeypatch.setattr(sys, "argv", [str(path)])
    png = path.with_suffix(".png")
    png.unlink(missing_ok=True)
    runpy.run_path(str(path), run_name="__main__")
    assert png.exists() and png.stat().st_size > 1000
