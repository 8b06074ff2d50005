"""One variant of a study on its own: its database, its inputs, and a run of it alone.

``variant_database(study, i)`` is the database the study ran variant ``i`` on (save it with
:func:`vm_studio.model.storage.save_muscle_db` to run it with ``vm-studio simulate``), and
:func:`run_variant` runs it alone with :class:`~vm_studio.core.MuscleBlock`: the study's results are
these bits.
"""

from __future__ import annotations

import numpy as np

from vm_studio.core.signals import time_grid
from vm_studio.study.chunk import build_variant

__all__ = ["run_variant", "variant_database", "variant_inputs"]


def _values(study, variant_id: int):
    rows, _ = study.variant_rows()
    if not 0 <= variant_id < len(rows):
        raise IndexError(f"variant {variant_id} out of range 0..{len(rows) - 1}")
    return rows[variant_id]


def variant_database(study, variant_id: int):
    """The muscle database (with its own fibre-type database) of variant ``variant_id``.

    Raises ValueError or KeyError when the variant's values cannot be applied (an invalid variant)."""
    db, _, _ = build_variant(study.muscle_db, study.muscles, study.parameters, _values(study, variant_id))
    return db


def variant_inputs(study, variant_id: int, muscle: str | None = None) -> dict[str, np.ndarray]:
    """{"time_s": grid, signal: samples} of variant ``variant_id`` for ``muscle`` (default: the study's
    first muscle; its ``muscle_inputs`` replace the study's signals): the samples the study ran on."""
    _, _, overrides = build_variant(
        study.muscle_db, study.muscles, study.parameters, _values(study, variant_id)
    )
    t = time_grid(study.duration_s, study.dt_s)
    out = {"time_s": t}
    for name, signal in study.inputs.items():
        out[name] = signal.evaluate(t, overrides.get(name))
    for name, signal in study.muscle_inputs.get(muscle or study.muscles[0], {}).items():
        out[name] = signal.evaluate(t)
    return out


def run_variant(study, variant_id: int) -> dict:
    """Run variant ``variant_id`` alone, one :class:`~vm_studio.core.MuscleBlock` per muscle of the study;
    returns {muscle name: SimulationResult}."""
    from vm_studio.core import MuscleBlock
    from vm_studio.model.compile import compile_muscle

    db = variant_database(study, variant_id)
    out = {}
    for name in study.muscles:
        signals = variant_inputs(study, variant_id, name)
        block = MuscleBlock(compile_muscle(db, name), dt=study.dt_s, scheme=study.scheme)
        out[name] = block.simulate(
            signals["time_s"],
            signals["activation"],
            signals["path_length_m"],
            signals.get("stimulus_pps"),
            interpolation=study.interpolation,
        )
    return out
