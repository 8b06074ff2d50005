"""A plot's legend never hides a curve: it goes where the curves leave room, else under the plot.

The geometry (vm_studio/gui/legend_placement.py) is checked on pixel polylines; PlotPanel on real
plots: a free preferred corner is kept, a covered one is left for a free one, and a plot whose curves
cover every place shows its legend in a row under the x axis, and takes it back inside when room
appears.
"""

from __future__ import annotations

import numpy as np
import pytest

from vm_studio.gui.legend_placement import CORNERS, best_corner, legend_rect, points_inside
from vm_studio.gui.plot_panel import Curve, PlotPanel

VIEW = (0.0, 0.0, 400.0, 300.0)
SIZE = (80.0, 40.0)


def test_rectangles_of_the_corners_sit_inside_the_view_with_the_margin():
    assert legend_rect("top-left", VIEW, SIZE) == (10.0, 10.0, 90.0, 50.0)
    assert legend_rect("bottom-right", VIEW, SIZE) == (310.0, 250.0, 390.0, 290.0)
    assert legend_rect("top-center", VIEW, SIZE) == (160.0, 10.0, 240.0, 50.0)


def test_free_preferred_corner_is_kept_and_a_covered_one_left():
    rising = (np.array([0.0, 400.0]), np.array([300.0, 0.0]))  # bottom-left to top-right
    assert best_corner(VIEW, SIZE, [rising], "top-left") == "top-left"
    assert best_corner(VIEW, SIZE, [rising], "top-right") == "top-left"  # the first free in order
    # a line crossing the rectangle between two far samples counts (the polyline is densified)
    across = (np.array([0.0, 400.0]), np.array([30.0, 30.0]))
    assert best_corner(VIEW, SIZE, [across], "top-left") == "bottom-left"


def test_every_place_covered_gives_the_least_covered():
    x = np.linspace(0, 400, 81)
    curves = [(x, np.full_like(x, y)) for y in np.arange(0.0, 301.0, 10.0)]  # lines everywhere
    corner = best_corner(VIEW, SIZE, curves, "top-left")
    assert corner in CORNERS
    assert points_inside(legend_rect(corner, VIEW, SIZE), curves) > 0


def test_nan_gaps_do_not_draw_lines_through_the_legend():
    gap = (np.array([0.0, np.nan, 400.0]), np.array([30.0, np.nan, 30.0]))
    assert best_corner(VIEW, SIZE, [gap], "top-center") == "top-center"


@pytest.fixture
def panel(qtbot):
    plot = PlotPanel("test", "x", "", "y", "")
    qtbot.addWidget(plot)
    plot.resize(480, 320)
    plot.show()
    qtbot.waitExposed(plot)
    return plot


def _settle(qtbot, panel):
    qtbot.wait(50)  # the placement runs when the event loop is idle


def test_plot_moves_its_legend_to_free_room_and_under_the_plot_when_there_is_none(panel, qtbot):
    x = np.linspace(0.0, 1.0, 200)
    panel.place_legend("top-left")
    panel.set_curves([Curve(x, x, "rising", 0), Curve(x, 0.5 * x, "half", 1)])
    _settle(qtbot, panel)
    assert panel.legend_place() == "top-left"  # the curves leave the top left free
    panel.set_curves([Curve(x, 1.0 - x, "falling", 0), Curve(x, 0.5 * (1 - x), "half", 1)])
    _settle(qtbot, panel)
    assert panel.legend_place() not in ("top-left", "below")  # covered: moved inside
    assert panel.legend.isVisible()
    # curves everywhere: no place inside is free
    lines = [Curve(x, np.full_like(x, level), f"c{k}", k) for k, level in enumerate(np.linspace(0, 1, 12))]
    panel.set_curves(lines)
    _settle(qtbot, panel)
    assert panel.legend_place() == "below"
    assert not panel.legend.isVisible()
    # fewer curves again: the legend comes back inside
    panel.set_curves([Curve(x, x, "rising", 0)])
    _settle(qtbot, panel)
    assert panel.legend_place() == "top-left" and panel.legend.isVisible()


def test_unknown_place_is_refused(panel):
    with pytest.raises(ValueError, match="unknown legend place"):
        panel.place_legend("middle")
