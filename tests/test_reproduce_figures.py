"""The examples' figures follow the reproduction's rules: no legend or note
covers data (`flc_blocks.reproduce.figures.legend_overlaps`), and nothing
is clipped without saying so."""

import runpy
import shutil
import sys
from pathlib import Path

import matplotlib
import pytest

from flc_blocks.reproduce.figures import legend_outside, legend_overlaps

matplotlib.use("Agg")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_legend_overlaps_counts_the_points_a_legend_covers():
    """A legend in the middle of a flat line covers some of its samples; a
    legend outside the axes covers none."""
    import matplotlib.pyplot as plt
    import numpy as np
    fig, ax = plt.subplots()
    ax.plot(np.linspace(0, 1, 50), np.ones(50), label="flat")
    ax.legend(loc="center")
    (name, label, n), = legend_overlaps(fig)
    assert label == "flat" and n > 0
    legend_outside(ax)
    assert legend_overlaps(fig) == []
    plt.close(fig)


@pytest.mark.parametrize("name", ["dc_motor.py", "supply_vessel.py"])
def test_example_figure_legends_cover_no_data(name, monkeypatch, tmp_path):
    """Run as a copy in a temporary folder (its figure saved there): every
    axes' legend and note clear of the plotted points, and no value axis
    limited below the data it plots."""
    import numpy as np
    copy = Path(shutil.copy(EXAMPLES / name, tmp_path))
    monkeypatch.setattr(sys, "argv", [str(copy)])
    monkeypatch.chdir(tmp_path)
    fig = runpy.run_path(str(copy), run_name="__main__")["fig"]
    assert legend_overlaps(fig) == []
    for ax in fig.axes:
        low, high = ax.get_ylim()
        for line in ax.get_lines():
            y = np.asarray(line.get_ydata(), dtype=float)
            if y.size > 2:                       # a signal, not a marker
                assert low <= np.nanmin(y) and np.nanmax(y) <= high
