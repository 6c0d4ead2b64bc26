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
    visible = [ax for ax in fig.axes if ax.get_visible() and ax.axison]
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


def _texts(fig):
    return [t.get_text() for t in fig.texts] + [fig._suptitle.get_text()]


def test_figure_explains_itself():
    """Legend (samples, start, position, contact bands), axis labels with units, and a caption with seed, T, r_comm."""
    r = otbench.explore(otbench.paper_scenario().replace(N=90, M=80, r_comm=float("inf")))
    fig = figure_paper(r, snapshots=[0, 10, 20, 30], agent=0)
    panels = [ax for ax in fig.axes if ax.get_visible() and ax.axison]
    legend_cells = [ax for ax in fig.axes if ax.get_visible() and not ax.axison]
    assert len(panels) == 5 and len(legend_cells) == 1          # four snapshots + W_UB, the sixth cell the legend
    labels = [t.get_text() for t in legend_cells[0].get_legend().get_texts()]
    for needed in ("sample point with weight left", "sample point depleted", "start", "position at t",
                   "exchanged views"):
        assert any(needed in lab for lab in labels), needed
    for ax in panels[:4]:
        assert ax.get_xlabel() == "x (domain units)" and ax.get_ylabel() == "y (domain units)"
        assert ax.xaxis.get_ticklabels()[0].get_fontsize() >= 8
    assert "mass" in panels[4].get_ylabel() and "domain units" in panels[4].get_ylabel()
    caption = " ".join(_texts(fig))
    assert "seed 36" in caption and f"T = {r.T}" in caption and "r_comm = inf" in caption and "N = 90" in caption


def test_figure_caption_names_the_samples_file_not_the_seed():
    """With samples from a file the caption names the file, not the (unused) seed."""
    sc = otbench.paper_scenario().replace(N=40, M=30)
    samples = otbench.draw_samples(sc.replace(seed=5))
    r = otbench.explore(sc.replace(samples_file="/data/my_points.csv"), samples)
    caption = " ".join(_texts(figure_paper(r)))
    assert "samples from file my_points.csv" in caption and "seed" not in caption


def test_snapshots_beyond_T_are_drawn_once_and_say_so():
    """Snapshots past T are drawn at T with the asked step in the title; repeats give one panel; no empty panels."""
    r = otbench.explore(otbench.paper_scenario().replace(N=40, M=30))
    fig = figure_paper(r, snapshots=[0, r.T, r.T + 5, r.T + 9])
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible() and ax.axison]
    assert titles[:2] == ["t = 0", f"t = {r.T}"] and len(titles) == 3
    assert all(ax.get_visible() is False or ax.axison or ax.get_legend() is not None for ax in fig.axes)


def test_contact_steps_merge_into_bands():
    """Consecutive contact steps become one band each (the W_UB panel draws runs, not single steps)."""
    from otbench.plotting import _runs

    assert _runs([1, 2, 3, 7, 9, 10]) == [(1, 3), (7, 7), (9, 10)] and _runs([]) == []


def test_bound_panel_ends_at_w_ub_at_T_when_a_merge_lowered_it():
    """Where a merge empties an agent's view after its last step, the panel ends at W_UB(T) and its title says so."""
    from otbench.scenario import Scenario

    rng = np.random.default_rng(17)  # (the two-agent run of tests/test_result.py: agent 0's view emptied by a merge)
    starts = tuple((float(x), float(y)) for x, y in rng.uniform(0, 100, (2, 2)))
    sc = Scenario(domain=(100.0, 100.0), means=((50.0, 50.0),), covariances=(((400.0, 0.0), (0.0, 400.0)),),
                  mixture_weights=(1.0,), N=30, M=20, starts=starts, h=3, u_max=5.0, seed=17, r_comm=30.0)
    r = otbench.explore(sc)
    final = r.final_w_ub()[0]
    assert final < r.w_ub(0)[1][-1]
    fig = figure_paper(r, snapshots=[0, r.T], agent=0)
    panel = [ax for ax in fig.axes if ax.get_visible() and ax.axison][-1]
    last = panel.get_lines()[-1]
    assert (last.get_xdata()[-1], last.get_ydata()[-1]) == (r.T, final)
    assert panel.get_title() == f"bound W_UB of agent 0: {final:.4g} at T = {r.T}"


def test_plot_bound_trace_draws_one_panel_per_agent_and_one_for_the_team():
    """The trace figure has a panel per agent (W_UB, literal W, failures in the title) and one for the team."""
    import otbench
    from otbench.plotting import plot_bound_trace
    from otbench.bound.trace import bound_trace

    sc = otbench.paper_scenario().replace(M=60, N=50, seed=4, r_comm=500.0)
    frame = bound_trace(sc).frame
    fig = plot_bound_trace(frame, title="t")
    axes = fig.get_axes()
    assert len(axes) == 4
    labels = [t.get_text() for t in axes[3].get_legend().get_texts()]
    assert labels.count("contact (merge)") == 1 and "team bound (empirical)" in labels
    bad = frame[(frame.agent == 0) & frame.violation]
    assert (f"{len(bad)} of" in axes[0].get_title()) == (len(bad) > 0)
