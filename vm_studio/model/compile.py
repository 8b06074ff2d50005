"""The bridge from the domain model to the numerical core (docs/dev-contracts.md "compile.py").

``compile_muscle`` turns one muscle of a muscle database (with its fibre-type database) into a
self-contained :class:`vm_studio.core.BlockParameters`: derived morphometry (spec 3.2), the half mass
(spec 5.3), the coefficients of every fibre type the muscle uses in recruitment-rank order with time
constants converted ms -> s (spec 0), and the units in recruitment order with their thresholds
(spec 4.2-4.5, 6, via :func:`vm_studio.model.recruitment.recruitment_order`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from vm_studio.core import BlockParameters, FiberParameters
from vm_studio.core.parameters import GLOBAL_KEYS, TYPE_ARRAY_KEYS
from vm_studio.model import derived, validation
from vm_studio.model.recruitment import recruitment_order
from vm_studio.model.schema import COEFFICIENTS, FIRST_LEVEL

if TYPE_CHECKING:
    from vm_studio.model.fibertypes import FiberType, FiberTypeDatabase, Value
    from vm_studio.model.muscles import MuscleDatabase

__all__ = [
    "CORE_TYPE_VALUES",
    "compile_fiber",
    "compile_muscle",
    "core_type_values",
    "fiber_type_coefficients",
]

#: Model key -> (core key, divisor to the core's unit) of every fibre-type value the core takes
#: (schema first-level values and coefficients whose core_key is one of TYPE_ARRAY_KEYS).
CORE_TYPE_VALUES: dict[str, tuple[str, float]] = {
    param.key: (param.core_key, param.core_divisor)
    for param in FIRST_LEVEL + COEFFICIENTS
    if param.core_key in TYPE_ARRAY_KEYS and param.core_key not in ("fraction", "rank")
}


def core_type_values(values: Mapping[str, Value]) -> dict[str, float]:
    """The core's coefficients (TYPE_ARRAY_KEYS without fraction/rank, times in s) of a mapping of
    fibre-type values in the model's keys and units (a FiberType's ``values``, a database row)."""
    return {core: float(values[key]) / divisor for key, (core, divisor) in CORE_TYPE_VALUES.items()}


def fiber_type_coefficients(fiber_type: FiberType) -> dict[str, float]:
    """Core coefficients (TYPE_ARRAY_KEYS without fraction/rank) of a model FiberType, times in s."""
    return core_type_values(fiber_type.values)


def _globals(fiber_db: FiberTypeDatabase) -> dict[str, float]:
    return {key: float(fiber_db.globals[key]) for key in GLOBAL_KEYS}


def compile_muscle(
    muscle_db: MuscleDatabase, name_or_index: str | int, initial_length_method: str = "equilibrium"
) -> BlockParameters:
    """BlockParameters of one muscle (by name or row index) of ``muscle_db``.

    Parameters
    ----------
    muscle_db : vm_studio.model.muscles.MuscleDatabase
        Supplies the muscle, its fibre-type database and the recruitment mode.
    name_or_index : str or int
    initial_length_method : {"equilibrium", "closed_form"}
        Initial CE length rule (decisions item 9; spec 5.6).

    Raises
    ------
    ValueError
        With a message naming the muscle when it cannot be simulated (no units, L0 <= 0, ...);
        :class:`~vm_studio.model.validation.InvalidModelError` when validation reports an error for the
        muscle's row, its name, the globals or a fibre type it uses (the messages of ``vm-studio check``).
    """
    muscle = muscle_db.muscle(name_or_index)
    fiber_db = muscle_db.fiber_db
    mode = muscle_db.recruitment_mode
    label = f"muscle {muscle.name!r}"
    row = next(i for i, m in enumerate(muscle_db.muscles) if m is muscle)
    found = validation.muscle_errors_for(muscle_db, row)
    if found:
        raise validation.InvalidModelError(label, found)
    for key in ("mass_g", "l0_cm", "l0t_cm", "path_lmax_cm"):
        value = float(getattr(muscle, key))
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{label}: {key} must be > 0 to simulate, got {value!r}")
    if mode in ("natural", "natural_no_leff", "natural_continuous") and not (0.0 < float(muscle.ur) < 1.0):
        raise ValueError(f"{label}: Ur must be in (0, 1), got {muscle.ur!r}")
    try:
        plan = recruitment_order(muscle, fiber_db, mode)
    except KeyError as exc:
        raise ValueError(f"{label} uses a fibre type missing from the fibre-type database: {exc}") from None
    if not plan:
        raise ValueError(f"{label} has no motor units (every fibre type has 0 units)")
    db_types: list[int] = []
    for unit in plan:
        if unit.type_index not in db_types:
            db_types.append(unit.type_index)
    db_types.sort(key=lambda i: (fiber_db.types[i].values["rank"], i))
    local = {db_index: k for k, db_index in enumerate(db_types)}
    types: dict[str, list[float]] = {key: [] for key in TYPE_ARRAY_KEYS}
    names = []
    for db_index in db_types:
        ft = fiber_db.types[db_index]
        names.append(ft.name)
        for key, value in fiber_type_coefficients(ft).items():
            types[key].append(value)
        types["fraction"].append(float(muscle.composition[ft.name].fraction))
        types["rank"].append(float(ft.values["rank"]))
    lmax = derived.fascicle_lmax_l0(muscle, fiber_db)
    if not (math.isfinite(lmax) and lmax > 0.0):
        raise ValueError(f"{label}: fascicle Lmax must be > 0, got {lmax!r}; check Lpath, L0T and L0")
    return BlockParameters(
        name=muscle.name,
        f0_n=derived.f0_n(muscle, fiber_db),
        l0_m=float(muscle.l0_cm) / 100.0,
        l0t_m=float(muscle.l0t_cm) / 100.0,
        moving_mass_kg=float(muscle.mass_g) / 2000.0,  # half the muscle mass in kg (spec 5.3)
        fascicle_lmax_l0=lmax,
        pcsa_cm2=derived.pcsa_cm2(muscle),
        ur=float(muscle.ur),
        recruitment_mode=mode,
        globals=_globals(fiber_db),
        type_names=tuple(names),
        types={key: np.asarray(values, dtype=np.float64) for key, values in types.items()},
        units={
            "unit_type_index": np.asarray([local[u.type_index] for u in plan], dtype=np.int64),
            "unit_pcsa_fraction": np.asarray([float(u.pcsa) for u in plan], dtype=np.float64),
            "unit_threshold": np.asarray([float(u.threshold) for u in plan], dtype=np.float64),
        },
        initial_length_method=initial_length_method,
        comments=str(muscle.comments),
    )


def compile_fiber(
    fiber_db: FiberTypeDatabase, type_name_or_index: str | int, lmax_l0: float = 1.3
) -> FiberParameters:
    """FiberParameters of one fibre type of ``fiber_db`` for the isolated-fibre protocol.

    ``lmax_l0`` is the fascicle Lmax (L0) that normalises FPE1 (spec 1.1 item 2). Raises
    :class:`~vm_studio.model.validation.InvalidModelError` when validation reports an error for the
    globals or this type.
    """
    if isinstance(type_name_or_index, str):
        index = fiber_db.type_index(type_name_or_index)
    else:
        index = int(type_name_or_index)
    ft = fiber_db.types[index]
    found = validation.fiber_errors_for(fiber_db, [ft.name])
    if found:
        raise validation.InvalidModelError(f"fibre type {ft.name!r}", found)
    return FiberParameters(
        name=ft.name,
        coefficients=fiber_type_coefficients(ft),
        globals=_globals(fiber_db),
        lmax_l0=float(lmax_l0),
    )
