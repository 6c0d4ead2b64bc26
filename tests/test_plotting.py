"""Tests of otbench.plotting: the paper's figure and the T histogram."""

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

import otbench  # noqa: E402
from otbench.plotting import default_snapshots, figure_paper, plot_T_distribution, save_figure  # noqa: E402


def test_default_snapshots_follow_the_paper_when_they_fit():
    """Runs longer than 1000 steps get the paper's steps 0, 600, 800, 1000 and T; short runs get quarters."""
    assert default_snapshots(1092) == (0, 600, 800, 1000, 1092)
    assert default_snapshots(40) == (0, 10, 20, 30, 40)


def test_figure_has_snapshots_and_bound_panel(tmp_path):
    """The figure has one panel per snapshot plus the W_UB curve of the chosen agent."""
    r = otbench.explore(otbench.paper_scenario().replace(N=90, M=80))
    fig = figure_paper(r, snapshots=[0, 10, r.T], agent=1)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 4
    assert [ax.get_title() for ax in visible[:3]] == ["t = 0", "t = 10", f"t = {r.T}"]
    line = visible[3].get_lines()[0]
    assert np.array_equal(line.get_ydata(), r.w_ub(1)[1])
    save_figure(fig, tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 1000


def test_figure_rejects_a_bad_agent():
    """Asking for the curve of an agent that does not exist is a ValueError naming the range."""
    r = otbench.explore(otbench.paper_scenario().replace(N=20, M=10))
    with pytest.raises(ValueError, match=r"agent must be in \[0, 2\]"):
        figure_paper(r, agent=3)


def test_T_histogram_marks_the_bounds():
    """The histogram marks M/n_a, M and the paper's T as vertical lines."""
    fig = plot_T_distribution([1000, 1100, 2300], M=3000, n_agents=3)
    xs = sorted(ln.get_xdata()[0] for ln in fig.axes[0].get_lines())
    assert xs == [1000, 1092, 3000]
