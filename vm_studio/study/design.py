"""Designs: the table of variants of a study (docs/studies.md "Designs").

- ``grid``: every combination of the parameters' grid values (the first parameter varies slowest);
- ``list``: the variants written in the study file;
- ``random``: ``n`` independent uniform draws (numpy's default generator, ``seed``);
- ``latin_hypercube``, ``sobol``: ``n`` points of :mod:`scipy.stats.qmc` (scrambled, ``seed``; Sobol
  needs a power of 2);
- ``saltelli``: Saltelli's design for Sobol indices (SALib), N (a power of 2) base points, N (D + 2)
  variants (N (2D + 2) with ``second_order``);
- ``morris``: Morris trajectories (SALib), ``n`` trajectories of D + 1 variants on ``levels`` levels.

The unit-interval designs give points in [0, 1]^D, mapped onto each parameter by
:meth:`~vm_studio.study.parameters.VariedParameter.from_unit`; the same seed always gives the same table.
"""

from __future__ import annotations

import itertools
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["DESIGNS", "UNIT_DESIGNS", "Design", "design_rows"]

DESIGNS = ("grid", "list", "random", "latin_hypercube", "sobol", "saltelli", "morris")
#: Designs drawn in the unit hypercube and mapped onto the parameters.
UNIT_DESIGNS = ("random", "latin_hypercube", "sobol", "saltelli", "morris")


@dataclass(frozen=True)
class Design:
    """How the variants are chosen (see the module docstring)."""

    type: str
    n: int | None = None
    seed: int = 0
    levels: int = 4
    second_order: bool = False
    variants: tuple[tuple[Any, ...], ...] = field(default_factory=tuple)


def unit_problem(n_parameters: int) -> dict:
    """The SALib problem of the unit hypercube (names x0, x1, ...; every bound [0, 1])."""
    return {
        "num_vars": n_parameters,
        "names": [f"x{i}" for i in range(n_parameters)],
        "bounds": [[0.0, 1.0]] * n_parameters,
    }


def _qmc(engine_class, d: int, seed: int, **options):
    try:
        return engine_class(d, rng=seed, **options)
    except TypeError:  # scipy < 1.15 names it seed
        return engine_class(d, seed=seed, **options)


def unit_points(design: Design, n_parameters: int) -> np.ndarray:
    """The design's points in [0, 1]^D, one row per variant (unit-interval designs only)."""
    d = n_parameters
    if design.type == "random":
        return np.random.default_rng(design.seed).random((int(design.n), d))
    if design.type == "latin_hypercube":
        from scipy.stats import qmc

        return _qmc(qmc.LatinHypercube, d, design.seed).random(int(design.n))
    if design.type == "sobol":
        from scipy.stats import qmc

        return _qmc(qmc.Sobol, d, design.seed, scramble=True).random_base2(int(design.n).bit_length() - 1)
    if design.type == "saltelli":
        from SALib.sample import sobol as sobol_sample

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return sobol_sample.sample(
                unit_problem(d), int(design.n), calc_second_order=design.second_order, seed=design.seed
            )
    if design.type == "morris":
        from SALib.sample import morris as morris_sample

        return morris_sample.sample(
            unit_problem(d), int(design.n), num_levels=design.levels, seed=design.seed
        )
    raise ValueError(f"design {design.type!r} is not drawn in the unit hypercube")


def design_rows(design: Design, parameters) -> tuple[list[tuple[Any, ...]], np.ndarray | None]:
    """The variants: one tuple of values per variant (parameter order), and for unit-interval designs
    the points in [0, 1]^D they were mapped from (None otherwise)."""
    if design.type == "grid":
        return list(itertools.product(*(p.grid_values() for p in parameters))), None
    if design.type == "list":
        return [tuple(row) for row in design.variants], None
    points = unit_points(design, len(parameters))
    rows = [tuple(p.from_unit(u) for p, u in zip(parameters, point, strict=True)) for point in points]
    return rows, points


def n_variants(design: Design, n_parameters: int) -> int:
    """How many variants the design gives, without drawing them (for grid: see :func:`design_rows`)."""
    n = int(design.n or 0)
    if design.type == "saltelli":
        return n * (2 * n_parameters + 2 if design.second_order else n_parameters + 2)
    if design.type == "morris":
        return n * (n_parameters + 1)
    return n
