"""Compiled, self-contained parameter sets of the numerical core (spec 1, 3.2, 4, 5).

:class:`BlockParameters` is everything one musculotendon block needs; :class:`FiberParameters` is one
fibre type for the isolated-fibre protocol. Both hold plain floats, strings and 1-D numpy arrays in
model units with every time constant already converted from ms to s, and round-trip exactly through
``to_literal()`` / ``from_literal()`` (Python literals; floats keep their repr), which is how the
exporter embeds them in generated packages.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import ranges
from .kernel import layout as _layout

__all__ = [
    "GLOBAL_KEYS",
    "INITIAL_LENGTH_METHODS",
    "RECRUITMENT_MODES",
    "SCALAR_RANGES",
    "TYPE_ARRAY_KEYS",
    "UNIT_ARRAY_KEYS",
    "BlockParameters",
    "FiberParameters",
]

#: Recruitment modes (spec 4, 6); a field of the muscle database.
RECRUITMENT_MODES = ("natural", "natural_no_leff", "natural_continuous", "fes")
#: Initial CE length: exact passive equilibrium (default, decisions item 9) or VM's closed form (5.6).
INITIAL_LENGTH_METHODS = ("equilibrium", "closed_form")


#: Per-fibre-type arrays (one entry per fibre type used by the muscle, in recruitment-rank order): the
#: sources of the kernel's tpar columns (kernel/layout.py TABLE, the one declaration of a coefficient in
#: the core), then the type's PCSA fraction and recruitment rank. Time constants are in s (database
#: ms / 1000); TL is in s L0^2 (spec 7.2).
TYPE_ARRAY_KEYS = (*(src for src in _layout.sources("tpar").values() if src != "="), "fraction", "rank")

#: Per-unit arrays, in recruitment order.
UNIT_ARRAY_KEYS = ("unit_type_index", "unit_pcsa_fraction", "unit_threshold")

#: Accepted closed ranges (low, high, unit) of the block's scalar parameters. They hold every value the
#: muscle editor can produce (its bounds, spec 3.1: mass 1e-4-1e5 g, L0 0.01-100 cm, L0T 0.01-200 cm,
#: fascicle Lmax up to 5 L0, specific tension 0.1-1000 N/cm^2, so F0 = 9.4e-8-9.4e9 N) with a margin, and
#: keep every product of the kernel finite (forces of at most a few hundred F0, after the most violent
#: path jumps of the legal range; the mechanics rate K = F0 / (m L0) at most 1e24 1/s^2).
SCALAR_RANGES = {
    "f0_n": (1e-8, 1e10, "N"),
    "l0_m": (1e-5, 10.0, "m"),
    "l0t_m": (1e-5, 10.0, "m"),
    "moving_mass_kg": (1e-9, 100.0, "kg"),
    "fascicle_lmax_l0": (0.05, 10.0, "L0"),
}


_FIBER_SCALAR_KEYS = TYPE_ARRAY_KEYS[:-2]  # a fibre type without fraction and rank


def _finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return value


def _check_globals(owner: str, values: Mapping[str, float]) -> None:
    for key in GLOBAL_KEYS:
        _finite(f"{owner}: {key}", values[key])
    for key in ("k1", "kt", "ct"):
        if values[key] <= 0.0:
            raise ValueError(f"{owner}: {key} must be > 0, got {values[key]!r}")


def _check_type_coefficients(owner: str, get: Callable[[str], NDArray[np.float64]]) -> None:
    """Bounds the dynamics need (spec 3.4 item 6, 7.11): a clear error instead of a NaN trace."""
    for key in ("omega", "beta", "af", "bv_l0_per_s", "tf1_s", "tf3_s", "tl_s"):
        if not np.all(np.asarray(get(key)) > 0.0):
            raise ValueError(f"{owner}: {key} must be > 0 for every fibre type, got {get(key)!r}")
    if not np.all(np.asarray(get("vmax_l0_per_s")) < 0.0):
        raise ValueError(
            f"{owner}: vmax_l0_per_s must be < 0 (a shortening velocity), got {get('vmax_l0_per_s')!r}"
        )
    sag_on = np.asarray(get("as1")) != np.asarray(get("as2"))
    if np.any(sag_on & ~(np.asarray(get("ts_s")) > 0.0)):
        raise ValueError(f"{owner}: ts_s must be > 0 where as1 != as2 (sag is on), got {get('ts_s')!r}")
    yield_on = np.asarray(get("cy")) != 0.0
    if np.any(yield_on & ~(np.asarray(get("ty_s")) > 0.0)) or np.any(
        yield_on & ~(np.asarray(get("vy_l0_per_s")) > 0.0)
    ):
        raise ValueError(f"{owner}: ty_s and vy_l0_per_s must be > 0 where cy != 0 (yield is on)")


@dataclass
class BlockParameters:
    """Parameters of one musculotendon block (spec 1, 3.2, 4, 5), produced by ``model.compile``.

    Scalars: ``name``; ``f0_n`` (maximal tetanic force, N); ``l0_m`` (optimal fascicle length, m);
    ``l0t_m`` (tendon length at F0, m); ``moving_mass_kg`` (half the muscle mass, spec 5.3);
    ``fascicle_lmax_l0`` (spec 3.2); ``pcsa_cm2``; ``ur`` (activation at which all units are recruited);
    ``recruitment_mode`` (one of :data:`RECRUITMENT_MODES`); ``initial_length_method`` (one of
    :data:`INITIAL_LENGTH_METHODS`); the global coefficients of :data:`GLOBAL_KEYS`.

    Arrays: per fibre type (:data:`TYPE_ARRAY_KEYS`, plus ``type_names``), ordered by recruitment rank;
    per motor unit (:data:`UNIT_ARRAY_KEYS`) in recruitment order: ``unit_type_index`` (into the type
    arrays), ``unit_pcsa_fraction`` (of the whole muscle), ``unit_threshold`` (activation at which the
    unit turns on, spec 4.3 / 4.5 / 6).
    """

    name: str
    f0_n: float
    l0_m: float
    l0t_m: float
    moving_mass_kg: float
    fascicle_lmax_l0: float
    pcsa_cm2: float
    ur: float
    recruitment_mode: str
    globals: dict[str, float]
    type_names: tuple[str, ...]
    types: dict[str, NDArray[np.float64]]
    units: dict[str, NDArray[Any]]
    initial_length_method: str = "equilibrium"
    comments: str = ""

    def __post_init__(self) -> None:
        """Validate and normalise every field (raises ``ValueError`` naming the muscle and the field)."""
        self.name = str(self.name)
        self._check_scalars()
        self.globals = {key: float(self.globals[key]) for key in GLOBAL_KEYS}
        _check_globals(f"muscle {self.name!r}", self.globals)
        self.type_names = tuple(str(n) for n in self.type_names)
        self.types = self._checked_types()
        self.units = self._checked_units()

    def _check_scalars(self) -> None:
        """The scalar fields within SCALAR_RANGES (as floats), pcsa/ur finite, the modes known."""
        for key, (low, high, unit) in SCALAR_RANGES.items():
            value = _finite(f"muscle {self.name!r}: {key}", getattr(self, key))
            if value <= 0.0:
                raise ValueError(f"muscle {self.name!r}: {key} must be > 0, got {value!r}")
            if not low <= value <= high:
                raise ValueError(
                    f"muscle {self.name!r}: {key} must be in {low:g}..{high:g} {unit} (SCALAR_RANGES), "
                    f"got {value!r}"
                )
            setattr(self, key, value)
        self.pcsa_cm2 = _finite(f"muscle {self.name!r}: pcsa_cm2", self.pcsa_cm2)
        self.ur = _finite(f"muscle {self.name!r}: ur", self.ur)
        if self.recruitment_mode not in RECRUITMENT_MODES:
            raise ValueError(
                f"muscle {self.name!r}: recruitment_mode must be one of {RECRUITMENT_MODES}, "
                f"got {self.recruitment_mode!r}"
            )
        if self.initial_length_method not in INITIAL_LENGTH_METHODS:
            raise ValueError(
                f"muscle {self.name!r}: initial_length_method must be one of {INITIAL_LENGTH_METHODS}, "
                f"got {self.initial_length_method!r}"
            )

    def _checked_types(self) -> dict[str, NDArray[np.float64]]:
        """The fibre-type arrays: every TYPE_ARRAY_KEYS entry, one finite value per type, within bounds."""
        n_types = len(self.type_names)
        if n_types == 0:
            raise ValueError(f"muscle {self.name!r} has no fibre types")
        types: dict[str, NDArray[np.float64]] = {}
        for key in TYPE_ARRAY_KEYS:
            if key not in self.types:
                raise ValueError(f"muscle {self.name!r}: missing fibre-type array {key!r}")
            arr = np.array(self.types[key], dtype=np.float64).reshape(-1)
            if arr.shape != (n_types,):
                raise ValueError(
                    f"muscle {self.name!r}: {key} must have {n_types} entries, got {arr.shape[0]}"
                )
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"muscle {self.name!r}: {key} has non-finite values {arr.tolist()}")
            types[key] = arr
        _check_type_coefficients(f"muscle {self.name!r}", lambda k: types[k])
        if self.recruitment_mode == "fes" and not np.all(types["f_half_pps"] > 0.0):
            raise ValueError(f"muscle {self.name!r}: f_half_pps must be > 0 for FES recruitment")
        return types

    def _checked_units(self) -> dict[str, NDArray[Any]]:
        """The unit arrays: every UNIT_ARRAY_KEYS entry, one value per unit, type indices in range,
        fractions finite and >= 0, thresholds finite (and < 1 unless FES)."""
        n_types = len(self.type_names)
        units: dict[str, NDArray[Any]] = {}
        for key in UNIT_ARRAY_KEYS:
            if key not in self.units:
                raise ValueError(f"muscle {self.name!r}: missing unit array {key!r}")
            dtype = np.int64 if key == "unit_type_index" else np.float64
            units[key] = np.array(self.units[key], dtype=dtype).reshape(-1)
        n_units = units["unit_type_index"].shape[0]
        if n_units == 0:
            raise ValueError(f"muscle {self.name!r} has no motor units")
        for key, arr in units.items():
            if arr.shape != (n_units,):
                raise ValueError(f"muscle {self.name!r}: {key} must have {n_units} entries")
        if np.any(units["unit_type_index"] < 0) or np.any(units["unit_type_index"] >= n_types):
            raise ValueError(f"muscle {self.name!r}: unit_type_index out of range 0..{n_types - 1}")
        if not np.all(np.isfinite(units["unit_pcsa_fraction"])) or np.any(units["unit_pcsa_fraction"] < 0.0):
            raise ValueError(f"muscle {self.name!r}: unit_pcsa_fraction must be finite and >= 0")
        thresholds = units["unit_threshold"]
        if not np.all(np.isfinite(thresholds)):
            raise ValueError(f"muscle {self.name!r}: unit_threshold must be finite")
        if self.recruitment_mode != "fes" and np.any(thresholds >= 1.0):
            # spec 4.4 / 7.14: theta = 1 divides by zero in the envelope; validate 0 < Ur < 1.
            raise ValueError(
                f"muscle {self.name!r}: thresholds must be < 1 (Ur < 1), got {thresholds.max()!r}"
            )
        return units

    # ------------------------------------------------------------------ derived
    @property
    def n_types(self) -> int:
        """Number of fibre types."""
        return len(self.type_names)

    @property
    def n_units(self) -> int:
        """Number of simulated motor units."""
        return int(self.units["unit_type_index"].shape[0])

    @property
    def path_lmax_m(self) -> float:
        """The muscle's path Lmax in m (spec 3.2), from L0, L0T, the fascicle Lmax and the globals:
        the path whose passive equilibrium puts the fascicle at its Lmax."""
        return ranges.path_lmax_m(self.l0_m, self.l0t_m, self.fascicle_lmax_l0, self.globals)

    @property
    def path_length_range_m(self) -> tuple[float, float]:
        """(lowest, highest) path length in m the block accepts (:func:`ranges.path_length_range_m`):
        from max(0.5 L0, 0.3 x path Lmax), below which the tendon would be shorter than nothing or folded
        beyond any joint range, to the path the passive musculotendon stretches to at 10 F0. Inside it
        every output is finite; a path below the slack tendon gives a slack tendon (~0 force) and a
        fascicle at or above ranges.FASCICLE_LENGTH_MIN_L0."""
        return ranges.path_length_range_m(self.l0_m, self.l0t_m, self.fascicle_lmax_l0, self.globals)

    # ------------------------------------------------------------------ literal round trip
    def to_literal(self) -> dict[str, Any]:
        """A dict of Python literals (str, float, int, lists) that :meth:`from_literal` restores exactly."""
        return {
            "name": self.name,
            "f0_n": float(self.f0_n),
            "l0_m": float(self.l0_m),
            "l0t_m": float(self.l0t_m),
            "moving_mass_kg": float(self.moving_mass_kg),
            "fascicle_lmax_l0": float(self.fascicle_lmax_l0),
            "pcsa_cm2": float(self.pcsa_cm2),
            "ur": float(self.ur),
            "recruitment_mode": self.recruitment_mode,
            "initial_length_method": self.initial_length_method,
            "comments": self.comments,
            "globals": {k: float(v) for k, v in self.globals.items()},
            "type_names": list(self.type_names),
            "types": {k: [float(x) for x in v] for k, v in self.types.items()},
            "units": {
                k: ([int(x) for x in v] if k == "unit_type_index" else [float(x) for x in v])
                for k, v in self.units.items()
            },
        }

    @classmethod
    def from_literal(cls, literal: Mapping[str, Any]) -> BlockParameters:
        """Inverse of :meth:`to_literal`."""
        data = dict(literal)
        return cls(**data)

    def copy(self) -> BlockParameters:
        """An independent copy (arrays copied)."""
        return BlockParameters.from_literal(self.to_literal())

    def replace(self, **changes: Any) -> BlockParameters:
        """A copy with some fields changed (``dataclasses.replace`` with validation)."""
        literal = self.to_literal()
        literal.update(changes)
        return BlockParameters.from_literal(literal)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BlockParameters):
            return NotImplemented
        return self.to_literal() == other.to_literal()


#: Global (per database) coefficients, spec 1.1 / 1.3: the sources of the kernel's mpar columns that are
#: not BlockParameters fields (kernel/layout.py TABLE): viscosity, FPE1, FPE2 and FSE coefficients.
GLOBAL_KEYS = tuple(
    src
    for src in _layout.sources("mpar").values()
    if src != "=" and src not in {f.name for f in fields(BlockParameters)}
)


@dataclass
class FiberParameters:
    """One fibre type for the isolated-fibre protocol (spec 1.1).

    ``coefficients``: the keys of :data:`TYPE_ARRAY_KEYS` except ``fraction`` and ``rank`` as floats
    (time constants in s); ``globals``: :data:`GLOBAL_KEYS`; ``lmax_l0``: the fascicle Lmax used by
    FPE1, in L0.
    """

    name: str
    coefficients: dict[str, float]
    globals: dict[str, float]
    lmax_l0: float = 1.3

    def __post_init__(self) -> None:
        self.name = str(self.name)
        owner = f"fibre type {self.name!r}"
        missing = [k for k in _FIBER_SCALAR_KEYS if k not in self.coefficients]
        if missing:
            raise ValueError(f"{owner}: missing coefficients {missing}")
        self.coefficients = {k: _finite(f"{owner}: {k}", self.coefficients[k]) for k in _FIBER_SCALAR_KEYS}
        self.globals = {k: float(self.globals[k]) for k in GLOBAL_KEYS}
        _check_globals(owner, self.globals)
        _check_type_coefficients(owner, lambda k: np.array([self.coefficients[k]]))
        self.lmax_l0 = _finite(f"{owner}: lmax_l0", self.lmax_l0)
        if self.lmax_l0 <= 0.0:
            raise ValueError(f"{owner}: lmax_l0 must be > 0, got {self.lmax_l0!r}")

    def to_literal(self) -> dict[str, Any]:
        """A dict of Python literals; :meth:`from_literal` restores it exactly."""
        return dataclasses.asdict(self)

    @classmethod
    def from_literal(cls, literal: Mapping[str, Any]) -> FiberParameters:
        """Inverse of :meth:`to_literal`."""
        return cls(**literal)
