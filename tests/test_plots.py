"""Tests of tsfuzzy.plots: each helper draws on the given ax and returns it; labels come
from the method registry."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import tsfuzzy as tsf
from tsfuzzy.paper import examples

FAMILY = examples.stabilization_example


@pytest.fixture(scope="module")
def grid():
    return tsf.regions.feasibility_grid(FAMILY, [0.0, 10.0], [1.0, 1.6],
                                        ["quadratic", "global"], certify=False)


def test_region_legend_labels_come_from_the_registry(grid):
    fig, ax = plt.subplots()
    assert tsf.plots.plot_feasibility_grid(ax, grid) is ax
    labels = [t.get_text() for t in ax.legend().get_texts()]
    assert labels == [tsf.methods.METHODS[m].legend for m in grid.methods]
    with pytest.raises(ValueError, match="not in the grid"):
        tsf.plots.plot_feasibility_grid(ax, grid, methods=["nullsum"])
    plt.close(fig)


def test_frontier_and_box_and_level_set_draw_on_the_ax():
    front = tsf.regions.frontier(FAMILY, [0.0, 10.0], ["global"], tol=0.05, certify=False)
    fig, ax = plt.subplots()
    assert tsf.plots.plot_frontier(ax, front) is ax
    assert ax.get_legend_handles_labels()[1] == [tsf.methods.METHODS["global"].legend]
    ex = examples.doa_example()
    level = tsf.doa.level_set(ex.model, np.stack([np.eye(2)] * 2), ex.xbar, resolution=21)
    assert tsf.plots.plot_box(ax, ex.xbar) is ax
    assert tsf.plots.plot_level_set(ax, level, fill=True) is ax
    plt.close(fig)


def test_undecided_points_are_marked(grid):
    """A point that neither certificate decides gets an x of its own, labelled."""
    import dataclasses

    verdict = {m: v.copy() for m, v in grid.verdict.items()}
    verdict["global"][1, 1] = "undecided"
    feasible = {m: v.copy() for m, v in grid.feasible.items()}
    feasible["global"][1, 1] = False
    odd = dataclasses.replace(grid, verdict=verdict, feasible=feasible)
    fig, ax = plt.subplots()
    tsf.plots.plot_feasibility_grid(ax, odd)
    labels = [t.get_text() for t in ax.legend().get_texts()]
    legend = tsf.methods.METHODS["global"].legend
    assert labels[-1] == f"{legend}: undecided"
    assert ax.collections[-1].get_offsets().tolist() == [[10.0, 1.6]]
    plt.close(fig)
    fig, ax = plt.subplots()
    tsf.plots.plot_feasibility_grid(ax, grid)  # nothing undecided: no extra marks
    assert len(ax.collections) == len(grid.methods)
    plt.close(fig)
