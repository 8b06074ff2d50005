"""Where a plot's legend covers the fewest curve points (Qt-free geometry; numpy only).

A legend is anchored inside the plot at one of eight places (four corners, four edge centres).
:func:`best_corner` measures, for each place, how many points of the curves the legend's rectangle
would cover, in screen pixels (the curves densified so that a line crossing the rectangle between
two samples counts), and returns the free place nearest the preferred one, or the least covered.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

__all__ = ["CORNERS", "best_corner", "legend_rect", "points_inside"]

#: The places, as PlotPanel.place_legend names them: (vertical, horizontal) fractions of the view.
CORNERS: dict[str, tuple[float, float]] = {
    "top-left": (0.0, 0.0),
    "top-right": (0.0, 1.0),
    "bottom-left": (1.0, 0.0),
    "bottom-right": (1.0, 1.0),
    "top-center": (0.0, 0.5),
    "bottom-center": (1.0, 0.5),
    "center-left": (0.5, 0.0),
    "center-right": (0.5, 1.0),
}
#: Gap between the legend and the view's edge, in pixels (PlotPanel.place_legend's offset).
MARGIN_PX = 10.0
#: Most points per curve after densifying (enough for a one-pixel line across a 1600 px plot).
_MAX_POINTS = 4000


def legend_rect(
    corner: str, view: tuple[float, float, float, float], size: tuple[float, float]
) -> tuple[float, float, float, float]:
    """(left, top, right, bottom) in pixels of a legend of ``size`` (width, height) at ``corner`` of
    the ``view`` rectangle (left, top, width, height; y grows downwards)."""
    fy, fx = CORNERS[corner]
    left, top, width, height = view
    w, h = size
    margin_x = {0.0: MARGIN_PX, 0.5: 0.0, 1.0: -MARGIN_PX}[fx]
    margin_y = {0.0: MARGIN_PX, 0.5: 0.0, 1.0: -MARGIN_PX}[fy]
    x0 = left + fx * width - fx * w + margin_x
    y0 = top + fy * height - fy * h + margin_y
    return (x0, y0, x0 + w, y0 + h)


def _densified(x: np.ndarray, y: np.ndarray, step_px: float) -> tuple[np.ndarray, np.ndarray]:
    """The polyline (x, y) in pixels with points added so that consecutive points are at most
    ``step_px`` apart (NaN samples end a line)."""
    if x.size < 2:
        return x, y
    seg = np.hypot(np.diff(x), np.diff(y))
    seg = np.where(np.isfinite(seg), seg, 0.0)
    extra = np.minimum(np.ceil(seg / step_px).astype(int), _MAX_POINTS)
    total = int(extra.sum()) + 1
    if total > _MAX_POINTS:  # a very long line: coarser steps, same coverage of the rectangles
        return _densified(x, y, step_px * total / _MAX_POINTS)
    xs, ys = [x[:1]], [y[:1]]
    for i in np.flatnonzero(extra > 1):
        t = np.arange(1, extra[i]) / extra[i]
        xs.append(x[i] + t * (x[i + 1] - x[i]))
        ys.append(y[i] + t * (y[i + 1] - y[i]))
    xs.append(x[1:])
    ys.append(y[1:])
    return np.concatenate(xs), np.concatenate(ys)


def points_inside(
    rect: tuple[float, float, float, float], curves: Iterable[tuple[np.ndarray, np.ndarray]]
) -> int:
    """How many points of the (densified, pixel) ``curves`` lie in ``rect`` (left, top, right, bottom)."""
    left, top, right, bottom = rect
    count = 0
    for x, y in curves:
        inside = (x >= left) & (x <= right) & (y >= top) & (y <= bottom)
        count += int(np.count_nonzero(inside))
    return count


def best_corner(
    view: tuple[float, float, float, float],
    size: tuple[float, float],
    curves_px: Sequence[tuple[np.ndarray, np.ndarray]],
    preferred: str = "top-left",
) -> str:
    """The place for a legend of ``size`` pixels in ``view`` (left, top, width, height) that covers
    no point of ``curves_px`` (pixel polylines), the preferred one first, then the corners, then the
    edge centres; if every place covers some, the one covering the fewest (ties: the same order)."""
    dense = [_densified(np.asarray(x, float), np.asarray(y, float), 2.0) for x, y in curves_px]
    order = [preferred, *(c for c in CORNERS if c != preferred)]
    covered = {c: points_inside(legend_rect(c, view, size), dense) for c in order}
    return min(order, key=lambda c: (covered[c], order.index(c)))
