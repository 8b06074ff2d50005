"""Maximal musculotendon length of OpenSim muscles over their coordinates' ranges (spec 3.1 column 7).

Virtual Muscle's "whole muscle Lmax" is the longest musculotendon path at the anatomical limit. Here it
is computed with OpenSim itself: the coordinates are set, the state is realized to Position and
``Muscle.getLength(state)`` is read (the geometry path's length, via points and wrapping surfaces).

Algorithm
---------
1. **Free coordinates**: every coordinate of the model that is neither locked nor dependent (the
   dependent coordinate of a CoordinateCouplerConstraint follows its independent one). Locked
   coordinates stay at their default value. A coordinate whose range is empty is skipped.
2. **Crossed coordinates** of a muscle: a free coordinate along which the muscle's length changes by
   more than :data:`CROSSING_TOL_M` when it is swept over its range (``CROSSING_SAMPLES`` values) from
   the default pose and from ``CROSSING_BASES - 1`` seeded random poses.
3. **Grid**: muscles crossing the same coordinates share one grid over those coordinates' ranges (range
   ends included), ``n`` values per coordinate with ``n**k <= GRID_BUDGET`` (at most ``GRID_MAX_PER_DIM``);
   above 10 coordinates a seeded random sample of ``GRID_BUDGET`` poses plus the all-minimum and
   all-maximum corners replaces the grid.
4. **Refinement**: from each of the best ``REFINE_STARTS`` grid poses, a bounded Powell search (scipy)
   maximises the length with the coordinates inside their ranges; a coordinate that ends within
   :data:`SNAP` of a range end is also tried at the end itself.
5. **Wrap artefacts**: wrapping surfaces can make a path jump for a fraction of a degree (arm26's
   BIClong: +5 mm within 0.03 deg of shoulder elevation). Steps 4-5 use the length filtered against its
   neighbours at +-d (:class:`_Objective`), and the reported length is a real length at a real pose:
   the filtered maximum's own length, or, at a spike, its longest supporting neighbour's.

The result is the longest filtered length seen, never below the filtered grid maximum. It is exact
when the maximum lies at a range corner or in a smooth peak reached from a grid start; a peak narrower
than the grid spacing that no start leads to can be missed. Lengths in m, rotational coordinates in
rad, translational in m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from vm_studio.osim._opensim import coordinate_kind

CROSSING_TOL_M = 1e-6
"""A muscle crosses a coordinate when sweeping it changes the length by more than 1 µm."""
CROSSING_SAMPLES = 5
CROSSING_BASES = 3
GRID_BUDGET = 2000
GRID_MAX_PER_DIM = 41
REFINE_STARTS = 2
RANDOM_SEED = 20000117
SNAP = 1e-6
"""A refined coordinate this close to a range end (fraction of the range) is tried at the end itself."""
SPIKE_STEP_RAD = 1e-3
SPIKE_STEP_M = 1e-4
SPIKE_SLOPE_M_PER_RAD = 0.2
SPIKE_SLOPE_M_PER_M = 2.0
"""Wrap-artefact filter (step 5): a length more than K*d above both neighbours at +-d along a coordinate
is a spike (a path flipping round a wrapping surface), not anatomy. d = 1e-3 rad or 0.1 mm; K = 0.2 m/rad
(twice the largest human moment arms) or 2 m/m."""


@dataclass(frozen=True)
class FreeCoordinate:
    """A coordinate that the search varies (model units: rad for rotational, m for translational)."""

    name: str
    path: str
    kind: str
    range_min: float
    range_max: float
    default: float


@dataclass
class PathLmax:
    """The maximal musculotendon length of one muscle.

    Attributes
    ----------
    length_m : float
        Longest musculotendon length found, m.
    pose : dict of str to float
        Values of the crossed coordinates there (rad or m, by coordinate name).
    crossed : list of FreeCoordinate
        The coordinates the muscle crosses (empty: a constant path, ``length_m`` is that length).
    evaluations : int
        Number of poses at which this muscle's length was read.
    method : str
        Human-readable description of the search (for the muscle's comments).
    """

    length_m: float
    pose: dict[str, float]
    crossed: list[FreeCoordinate]
    evaluations: int
    method: str


def free_coordinates(model: Any, state: Any, osim: Any) -> list[FreeCoordinate]:
    """The coordinates the search varies (algorithm step 1), in the model's order."""
    out = []
    coordinates = model.getCoordinateSet()
    for i in range(coordinates.getSize()):
        c = coordinates.get(i)
        if c.getLocked(state) or c.isDependent(state):
            continue
        lo, hi = float(c.getRangeMin()), float(c.getRangeMax())
        if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
            continue
        out.append(
            FreeCoordinate(
                c.getName(),
                c.getAbsolutePathString(),
                coordinate_kind(osim, c),
                lo,
                hi,
                float(c.getDefaultValue()),
            )
        )
    return out


class _Poser:
    """Sets poses on one state and reads muscle lengths (realizing Position once per pose)."""

    def __init__(self, model: Any, state: Any, coordinates: Sequence[FreeCoordinate]) -> None:
        self.model = model
        self.state = state
        coordinate_set = model.getCoordinateSet()
        self._objects = {c.name: coordinate_set.get(c.name) for c in coordinates}
        self._defaults = {c.name: c.default for c in coordinates}
        self._assemble = model.getConstraintSet().getSize() > 0

    def lengths(self, values: dict[str, float], muscles: Sequence[Any]) -> list[float]:
        """Musculotendon lengths (m) of ``muscles`` with ``values`` set and every other free coordinate at
        its default value."""
        for name, obj in self._objects.items():
            obj.setValue(self.state, float(values.get(name, self._defaults[name])), False)
        if self._assemble:
            self.model.assemble(self.state)
        self.model.realizePosition(self.state)
        return [float(m.getLength(self.state)) for m in muscles]


def crossed_coordinates(
    poser: _Poser, coordinates: Sequence[FreeCoordinate], muscles: Sequence[Any]
) -> list[list[FreeCoordinate]]:
    """For each muscle, the free coordinates it crosses (algorithm step 2)."""
    rng = np.random.default_rng(RANDOM_SEED)
    bases: list[dict[str, float]] = [{c.name: c.default for c in coordinates}]
    for _ in range(CROSSING_BASES - 1):
        bases.append({c.name: float(rng.uniform(c.range_min, c.range_max)) for c in coordinates})
    crossed: list[list[FreeCoordinate]] = [[] for _ in muscles]
    for c in coordinates:
        change = np.zeros(len(muscles))
        for base in bases:  # the sweep's length change at each base pose, the others held
            sweep = np.array(
                [
                    poser.lengths({**base, c.name: float(value)}, muscles)
                    for value in np.linspace(c.range_min, c.range_max, CROSSING_SAMPLES)
                ]
            )
            change = np.maximum(change, np.ptp(sweep, axis=0))
        for k in np.flatnonzero(change > CROSSING_TOL_M):
            crossed[int(k)].append(c)
    return crossed


def _grid_poses(coords: Sequence[FreeCoordinate]) -> tuple[np.ndarray, str]:
    """Poses (rows) of the search grid over ``coords`` (algorithm step 3) and a description."""
    k = len(coords)
    lo = np.array([c.range_min for c in coords])
    hi = np.array([c.range_max for c in coords])
    per_dim = min(GRID_MAX_PER_DIM, math.floor(GRID_BUDGET ** (1.0 / k) + 1e-9))
    if per_dim >= 2:
        axes = [np.linspace(a, b, per_dim) for a, b in zip(lo, hi, strict=True)]
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([m.ravel() for m in mesh]), f"grid of {per_dim} values per coordinate"
    rng = np.random.default_rng(RANDOM_SEED)
    sample = lo + rng.random((GRID_BUDGET, k)) * (hi - lo)
    return np.vstack([lo, hi, sample]), f"{GRID_BUDGET} random poses plus the range corners"


def _slope_bound(coordinate: FreeCoordinate) -> tuple[float, float]:
    """(step delta, bound K on |dL/dq|) of the wrap-artefact filter for one coordinate."""
    if coordinate.kind == "translational":
        return SPIKE_STEP_M, SPIKE_SLOPE_M_PER_M
    return SPIKE_STEP_RAD, SPIKE_SLOPE_M_PER_RAD


class _Objective:
    """Length of one muscle with narrow spikes removed (algorithm step 5).

    ``filtered(q) = min(L(q), min_i max(L(q + d_i e_i), L(q - d_i e_i)) + K_i d_i)``, the neighbours
    taken inside the ranges. Where |dL/dq_i| <= K_i (every real path: moment arms are far below
    0.2 m) the filter returns L(q) itself; at a spike narrower than d_i it returns at most the
    neighbours' length + K_i d_i.
    """

    def __init__(self, poser: _Poser, muscle: Any, crossed: Sequence[FreeCoordinate]) -> None:
        self.poser = poser
        self.muscle = muscle
        self.names = [c.name for c in crossed]
        self.lo = np.array([c.range_min for c in crossed])
        self.hi = np.array([c.range_max for c in crossed])
        self.bounds = [_slope_bound(c) for c in crossed]
        self.evaluations = 0

    def length(self, q: np.ndarray) -> float:
        self.evaluations += 1
        return self.poser.lengths(dict(zip(self.names, (float(v) for v in q), strict=True)), [self.muscle])[0]

    def filtered(self, q: np.ndarray, raw: float | None = None) -> tuple[float, float, np.ndarray]:
        """(filtered length, best supporting length, the pose of that length) at pose ``q``."""
        q = np.clip(q, self.lo, self.hi)
        length = self.length(q) if raw is None else raw
        value, support, support_pose = length, length, q
        for i, (step, slope) in enumerate(self.bounds):
            sides = []
            for sign in (1.0, -1.0):
                neighbour = q.copy()
                neighbour[i] = q[i] + sign * step
                if self.lo[i] <= neighbour[i] <= self.hi[i]:
                    sides.append((self.length(neighbour), neighbour))
            if not sides:
                continue
            side_length, side_pose = max(sides, key=lambda item: item[0])
            if side_length + slope * step < value:
                value = side_length + slope * step
                support, support_pose = side_length, side_pose
        return value, support, support_pose


def maximise(poser: _Poser, muscles: Sequence[Any], crossed: Sequence[FreeCoordinate]) -> list[PathLmax]:
    """Maximal lengths of ``muscles``, which all cross exactly the coordinates ``crossed`` (steps 3-5)."""
    from scipy.optimize import minimize

    if not crossed:
        lengths = poser.lengths({}, muscles)
        return [
            PathLmax(length, {}, [], 1, "constant path (crosses no free coordinate)") for length in lengths
        ]
    names = [c.name for c in crossed]
    poses, grid_text = _grid_poses(crossed)
    table = np.array([poser.lengths(dict(zip(names, row, strict=True)), muscles) for row in poses])
    lo = np.array([c.range_min for c in crossed])
    span = np.array([c.range_max - c.range_min for c in crossed])
    results = []
    for j, muscle in enumerate(muscles):
        objective = _Objective(poser, muscle, crossed)
        column = table[:, j]
        best = (-np.inf, -np.inf, poses[0])  # (filtered, real length, pose of the real length)
        for start in np.argsort(-column, kind="stable")[:REFINE_STARTS]:
            start_pose = poses[int(start)]
            candidate = objective.filtered(start_pose, float(column[start]))
            best = max(best, candidate, key=lambda item: item[0])

            def negative(x: np.ndarray, objective: _Objective = objective) -> float:
                return -objective.filtered(lo + np.clip(x, 0.0, 1.0) * span)[0]

            found = minimize(
                negative,
                (start_pose - lo) / span,
                method="Powell",
                bounds=[(0.0, 1.0)] * len(crossed),
                options={"xtol": 1e-8, "ftol": 1e-13, "maxfev": 600},
            )
            x = np.clip(found.x, 0.0, 1.0)
            x = np.where(x < SNAP, 0.0, np.where(x > 1.0 - SNAP, 1.0, x))  # a range end, exactly
            for pose in (lo + np.clip(found.x, 0.0, 1.0) * span, lo + x * span):
                best = max(best, objective.filtered(pose), key=lambda item: item[0])
        _value, length, pose = best
        results.append(
            PathLmax(
                float(length),
                dict(zip(names, (float(v) for v in pose), strict=True)),
                list(crossed),
                len(poses) + objective.evaluations,
                f"{grid_text}, then a bounded Powell search from the best {REFINE_STARTS} poses",
            )
        )
    return results


def path_lmax_of_muscles(
    osim: Any, model: Any, state: Any, muscle_names: Sequence[str]
) -> dict[str, PathLmax]:
    """Maximal musculotendon length of each named muscle over its crossed coordinates' ranges (m).

    ``state`` is modified (coordinates are set); the other coordinates are left at their default values
    when the search is done.
    """
    coordinates = free_coordinates(model, state, osim)
    poser = _Poser(model, state, coordinates)
    muscle_set = model.getMuscles()
    muscles = [muscle_set.get(name) for name in muscle_names]
    crossed = crossed_coordinates(poser, coordinates, muscles)
    groups: dict[tuple[str, ...], list[int]] = {}
    for i, coords in enumerate(crossed):
        groups.setdefault(tuple(c.name for c in coords), []).append(i)
    out: dict[str, PathLmax] = {}
    for indices in groups.values():
        found = maximise(poser, [muscles[i] for i in indices], crossed[indices[0]])
        for i, result in zip(indices, found, strict=True):
            out[muscle_names[i]] = result
    poser.lengths({}, [])  # leave the state at the default pose
    return out


def describe_coordinate_value(coordinate: FreeCoordinate, value: float) -> str:
    """``value`` in the user's units: degrees for rotational coordinates, m otherwise."""
    if coordinate.kind == "rotational":
        return f"{math.degrees(value):.4g} deg"
    return f"{value:.6g} m"


def describe_range(coordinate: FreeCoordinate) -> str:
    """``name [min, max] unit`` (degrees for rotational coordinates)."""
    if coordinate.kind == "rotational":
        return (
            f"{coordinate.name} [{math.degrees(coordinate.range_min):.4g}, "
            f"{math.degrees(coordinate.range_max):.4g}] deg"
        )
    return f"{coordinate.name} [{coordinate.range_min:.6g}, {coordinate.range_max:.6g}] m"
