"""What the motor-unit PCSA editor's recruitment figures show (spec 4.3-4.5; paper Fig. 2, Fig. 6).

:func:`unit_thresholds` gives each unit's recruitment threshold and :func:`recruitment_plot_data` the
curves of the firing-frequency envelopes (Fig. 2) and of the PCSA-weighted effective activation (Fig. 6)
in each recruitment mode. Both read their arguments only, so private copies may be handed to a worker
thread; thresholds and envelopes come from :mod:`vm_studio.model.recruitment`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vm_studio.core.elements import RECRUITMENT_FLOOR
from vm_studio.model import recruitment
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.muscles import Muscle, MuscleDatabase

#: The recruitment modes whose units are recruited by activation U with a per-unit envelope.
NATURAL_MODES = ("natural", "natural_no_leff")


def unit_thresholds(
    muscle_db: MuscleDatabase, row: int, mode: str | None = None
) -> dict[tuple[str, int], float]:
    """Recruitment threshold per (type name, unit index) of muscle ``row`` in ``mode`` (default: the
    database's recruitment mode; spec 4.3 / 4.5)."""
    muscle = muscle_db.muscles[row]
    order_mode = mode or muscle_db.recruitment_mode
    result: dict[tuple[str, int], float] = {}
    for info in recruitment.recruitment_order(muscle, muscle_db.fiber_db, order_mode):
        result[(str(info.type_name), int(info.unit_index))] = float(info.threshold)
    return result


def recruitment_plot_data(muscle: Muscle, fiber_db: FiberTypeDatabase, mode: str) -> dict[str, Any]:
    """What the Fig. 2 and Fig. 6 plots show for ``muscle`` in recruitment ``mode`` (reads its arguments
    only, so private copies may be handed to a worker thread).

    - natural modes: each unit's firing-frequency envelope against U (thresholds Ur x cumulative
      PCSA) and the PCSA-weighted effective activation;
    - natural continuous: one lumped unit per type (its envelope from the exclusive type threshold)
      and the type weights w_t at a held activation (U_eff = U);
    - FES: no U-driven envelope (every recruited unit fires at the stimulus frequency); the
      recruited PCSA against the recruitment level, in the FES order.
    """
    order_mode = mode if mode in (*NATURAL_MODES, "natural_continuous", "fes") else "natural"
    order = recruitment.recruitment_order(muscle, fiber_db, order_mode)
    thresholds = [float(u.threshold) for u in order]
    u = np.unique(
        np.concatenate(
            [
                np.linspace(0.0, 1.0, 401),
                np.clip(np.array([*thresholds, RECRUITMENT_FLOOR]) - 1e-9, 0, 1),
                np.clip(np.array([*thresholds, RECRUITMENT_FLOOR]), 0, 1),
            ]
        )
    )
    curves: list[tuple[str, np.ndarray]] = []
    curve_types: list[tuple[str, bool]] = []
    total = np.zeros_like(u)
    recruited = np.zeros_like(u)
    for info in order:
        ft = fiber_db.type_by_name(info.type_name)
        fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
        recruited += float(info.pcsa) * (u >= float(info.threshold))
        if order_mode == "fes":
            continue
        f_env = np.asarray(recruitment.frequency_envelope(u, float(info.threshold), fmin, fmax), dtype=float)
        label = str(info.type_name) if order_mode == "natural_continuous" else ""
        curves.append((label or f"{info.type_name}{int(info.unit_index) + 1}", f_env))
        curve_types.append((str(info.type_name), all(t != info.type_name for t, _ in curve_types)))
        if fmax > 0:
            total += float(info.pcsa) * f_env / fmax
    weights: list[tuple[str, np.ndarray]] = []
    if order_mode == "natural_continuous" and order:
        w = np.array([recruitment.continuous_weights(float(x), np.array(thresholds)) for x in u])
        weights = [(f"w {info.type_name}", w[:, k]) for k, info in enumerate(order)]
    return {
        "mode": order_mode,
        "u": u,
        "curves": curves,
        "curve_types": curve_types,
        "effective": total,
        "recruited": recruited,
        "weights": weights,
        "thresholds": thresholds,
    }


__all__ = ["NATURAL_MODES", "recruitment_plot_data", "unit_thresholds"]
