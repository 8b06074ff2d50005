"""Parameter sets built by hand from the spec's numbers (spec 1.3 human Table 1, 4.1-4.3, 8.1-8.2).

Independent of ``vm_studio.model`` so that the core can be tested on its own.
"""

from __future__ import annotations

import numpy as np

from vm_studio.core import BlockParameters, FiberParameters, recruitment_plan
from vm_studio.model.compile import core_type_values

__all__ = ["HUMAN_GLOBALS", "HUMAN_TYPES", "human_fiber", "mixed_muscle"]

#: Human database globals, erratum Table 1 (spec 1.3).
HUMAN_GLOBALS = {
    "viscosity_f0_s_per_l0": 0.01, "c1": 23.0, "k1": 0.046, "lr1": 1.17, "c2": -0.02, "k2": -21.0,
    "lr2": 0.70, "ct": 27.8, "kt": 0.0047, "lrt": 0.964,
}  # fmt: skip
SPECIFIC_TENSION_N_PER_CM2 = 31.8
MUSCLE_DENSITY_G_PER_CM3 = 1.06

#: Human S and F types, erratum Table 1 (spec 1.3, 1.4); time constants in ms as in the database.
HUMAN_TYPES = {
    "S": {
        "rank": 2, "f_half_pps": 12.0, "fmin_f05": 0.5, "fmax_f05": 2.0,
        "omega": 1.12, "beta": 2.30, "rho": 1.62,
        "vmax_l0_per_s": -7.88, "cv0": 5.88, "cv1": 0.0,
        "av0": -4.70, "av1": 8.41, "av2": -5.34, "bv_l0_per_s": 0.35,
        "af": 0.56, "nf0": 2.1, "nf1": 5.0, "tl_ms": 0.088,
        "as1": 1.0, "as2": 1.0, "ts_ms": 1.0,
        "cy": 0.35, "vy_l0_per_s": 0.1, "ty_ms": 200.0,
        "tf1_ms": 34.3, "tf2_ms": 22.7, "tf3_ms": 47.0, "tf4_ms": 25.2,
    },
    "F": {
        "rank": 3, "f_half_pps": 20.0, "fmin_f05": 0.5, "fmax_f05": 2.0,
        "omega": 0.75, "beta": 1.55, "rho": 2.12,
        "vmax_l0_per_s": -9.15, "cv0": -5.70, "cv1": 9.18,
        "av0": -1.53, "av1": 0.0, "av2": 0.0, "bv_l0_per_s": 0.69,
        "af": 0.56, "nf0": 2.1, "nf1": 3.3, "tl_ms": 0.088,
        "as1": 1.76, "as2": 0.96, "ts_ms": 43.0,
        "cy": 0.0, "vy_l0_per_s": 1.0, "ty_ms": 1.0,
        "tf1_ms": 20.6, "tf2_ms": 13.6, "tf3_ms": 28.2, "tf4_ms": 15.1,
    },
}  # fmt: skip


def _model_units(values: dict) -> dict:
    """The core's coefficients of a fibre type given in the database's keys and units (with its rank)."""
    return {**core_type_values(values), "rank": values["rank"]}


def human_fiber(name: str, lmax_l0: float = 1.3) -> FiberParameters:
    """FiberParameters of the human S or F type (spec 1.3)."""
    coefficients = _model_units(HUMAN_TYPES[name])
    coefficients.pop("rank")
    return FiberParameters(name=name, coefficients=coefficients, globals=dict(HUMAN_GLOBALS), lmax_l0=lmax_l0)


def _default_apportion(fraction: float, n_units: int, rank: int) -> list[float]:
    weights = np.array([rank + i for i in range(1, n_units + 1)], dtype=float)  # spec 4.1 default
    return list(fraction * weights / weights.sum())


def mixed_muscle(
    mass_g: float = 100.0,
    l0_cm: float = 10.0,
    l0t_cm: float = 20.0,
    path_lmax_cm: float = 32.0,
    ur: float = 0.8,
    composition=(("S", 0.6, 5), ("F", 0.4, 2)),
    mode: str = "natural",
    name: str = "mixed",
    initial_length_method: str = "equilibrium",
) -> BlockParameters:
    """A human muscle (spec 8.1 first row by default) with the 60/40 S/F composition of spec 8.2.

    Derived values follow spec 3.2; thresholds and order follow spec 4 via the core's recruitment_plan.
    """
    g = HUMAN_GLOBALS
    pcsa = mass_g / (MUSCLE_DENSITY_G_PER_CM3 * l0_cm)
    f0 = pcsa * SPECIFIC_TENSION_N_PER_CM2
    fp = g["c1"] * g["k1"] * np.log1p(np.exp((1.0 - g["lr1"]) / g["k1"]))
    lt_star = g["kt"] * np.log(np.exp(fp / (g["ct"] * g["kt"])) - 1.0) + g["lrt"]
    lmax = (path_lmax_cm - l0t_cm * lt_star) / l0_cm
    names = [c[0] for c in composition]
    typed = [_model_units(HUMAN_TYPES[n]) for n in names]
    order = sorted(range(len(names)), key=lambda i: typed[i]["rank"])
    names = [names[i] for i in order]
    typed = [typed[i] for i in order]
    comp = [composition[i] for i in order]
    types = {}
    for key in typed[0]:
        types[key] = [t[key] for t in typed]
    types["fraction"] = [c[1] for c in comp]
    unit_pcsa = [_default_apportion(c[1], c[2], t["rank"]) for c, t in zip(comp, typed, strict=True)]
    if mode == "natural_continuous":
        unit_pcsa = [[c[1]] for c in comp]
    plan = recruitment_plan(mode, ur, types["rank"], types["fraction"], unit_pcsa)
    return BlockParameters(
        name=name,
        f0_n=f0,
        l0_m=l0_cm / 100.0,
        l0t_m=l0t_cm / 100.0,
        moving_mass_kg=mass_g / 2000.0,
        fascicle_lmax_l0=float(lmax),
        pcsa_cm2=pcsa,
        ur=ur,
        recruitment_mode=mode,
        globals=dict(g),
        type_names=tuple(names),
        types=types,
        units={
            "unit_type_index": [u.type_index for u in plan],
            "unit_pcsa_fraction": [u.pcsa_fraction for u in plan],
            "unit_threshold": [u.threshold for u in plan],
        },
        initial_length_method=initial_length_method,
    )
