"""The parameter schema: one table of every fibre-type parameter, global coefficient and muscle column
(spec 1.1, 1.3, 1.4, 3.1, 3.2; dev-contracts "Parameter keys").

The table drives validation bounds, YAML keys, sheet rows, header units, tooltips and help. Adding a
coefficient is one line in ``_TABLE``.

Defaults: first-level and muscle defaults are the blank column/row of spec 1.4 and 3.1 (fmin 0.5,
fmax 2.0, Ur 0.8); coefficient defaults are the human "S" type of erratum Table 1 (spec 1.3), used by
:meth:`FiberType.new_default`; global defaults are the feline generic coefficients of spec 1.4, which
are the built-in defaults of a new database.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

GROUPS = ("first_level", "coefficient", "global", "muscle", "derived")
KINDS = ("float", "int", "str")


@dataclass(frozen=True)
class Param:
    """One schema row.

    Attributes
    ----------
    key : str
        Dict / YAML key; the unit is part of the key where the quantity has a dimension.
    symbol : str
        Symbol as printed in the paper / spec (``"V0.5"``, ``"ω"``...).
    unit : str
        Unit shown in headers (``""`` for dimensionless, ``"L0/s"``, ``"ms"``...).
    default : float or int or str
        Value of a new item.
    lower, upper : float or None
        Bounds (inclusive unless ``lower_open`` / ``upper_open``); None = unbounded.
    group : str
        One of ``first_level``, ``coefficient``, ``global``, ``muscle``, ``derived``.
    element : str
        Model element: "FL", "FV", "Af", "L_eff", "sag", "yield", "rise/fall", "energy" for
        coefficients; "FPE1", "FPE2", "FSE", "general" for globals; "" otherwise.
    description : str
        Short help text (tooltip).
    spec : str
        Spec section(s) defining it.
    kind : str
        ``float``, ``int`` or ``str``.
    lower_open, upper_open : bool
        Whether the bound itself is excluded.
    reason : str
        Why the bounds are what they are (what the equation needs); part of every bound error.
    typical : (float, float) or None
        The physiological range the help gives (inclusive). A value inside the bounds but outside
        this range is legal and raises a validation warning.
    """

    key: str
    symbol: str
    unit: str
    default: float | int | str
    lower: float | None
    upper: float | None
    group: str
    element: str
    description: str
    spec: str
    kind: str = "float"
    lower_open: bool = False
    upper_open: bool = False
    reason: str = ""
    typical: tuple[float, float] | None = None

    @property
    def header(self) -> str:
        """Column/row header with its unit, e.g. ``"f0.5 (pps)"``."""
        return f"{self.symbol} ({self.unit})" if self.unit else self.symbol

    @property
    def core_key(self) -> str:
        """The core's name of this value (``vm_studio.core.parameters``): a time in ms (``tf1_ms``) is
        the core's time in s (``tf1_s``); every other key is the core's own."""
        return self.key[: -len("_ms")] + "_s" if self.unit == "ms" else self.key

    @property
    def core_divisor(self) -> float:
        """The core's value is the model's divided by this (1000 for ms -> s, else 1)."""
        return 1000.0 if self.unit == "ms" else 1.0

    def bounds_text(self) -> str:
        """Human-readable bounds, e.g. ``"> 0"``, ``"in (0, 1)"`` or ``""``."""
        lo, hi = self.lower, self.upper
        if lo is not None and hi is not None:
            opening, closing = "(" if self.lower_open else "[", ")" if self.upper_open else "]"
            return f"in {opening}{format_number(lo)}, {format_number(hi)}{closing}"
        if lo is not None:
            return f"{'>' if self.lower_open else '>='} {format_number(lo)}"
        if hi is not None:
            return f"{'<' if self.upper_open else '<='} {format_number(hi)}"
        return ""

    def valid_text(self) -> str:
        """The bounds with the unit, e.g. ``"in [0.1, 1000] pps"`` (``""`` when unbounded): the one
        wording of the valid range in bound errors, tooltips and the help's ranges table."""
        bounds = self.bounds_text()
        return f"{bounds} {self.unit}" if bounds and self.unit else bounds

    def in_bounds(self, value: float) -> bool:
        """True when ``value`` satisfies the bounds (strings are always in bounds)."""
        if self.kind == "str":
            return True
        if self.lower is not None and (value < self.lower or (self.lower_open and value == self.lower)):
            return False
        return not (
            self.upper is not None and (value > self.upper or (self.upper_open and value == self.upper))
        )

    def in_typical(self, value: float) -> bool:
        """True when ``value`` lies in the physiological range (always True without one)."""
        if self.kind == "str" or self.typical is None:
            return True
        return self.typical[0] <= value <= self.typical[1]

    def typical_text(self) -> str:
        """The physiological range with its unit, e.g. ``"1-500 ms"`` (``""`` without one)."""
        if self.typical is None:
            return ""
        unit = f" {self.unit}" if self.unit else ""
        return f"{format_number(self.typical[0])} to {format_number(self.typical[1])}{unit}"

    def bound_error(self, value: float) -> str:
        """The message for a value outside the bounds: field, value, valid range and the reason."""
        why = f": {self.reason}" if self.reason else ""
        return f"{self.symbol} must be {self.valid_text()}, got {format_number(value)}{why}"

    def typical_warning(self, value: float) -> str:
        """The message for a legal value outside the physiological range."""
        unit = f" {self.unit}" if self.unit else ""
        return (
            f"{self.symbol} = {format_number(value)}{unit} is outside the physiological range "
            f"{self.typical_text()} (legal, but check the value)"
        )

    def tooltip(self) -> str:
        """Tooltip text: description, unit, valid range and physiological range (the spec section
        stays in :attr:`spec`, for the developers' docs)."""
        parts = [f"{self.symbol}: {self.description}"]
        if self.unit:
            parts.append(f"unit: {self.unit}")
        valid = self.valid_text()
        if valid:
            parts.append(f"valid: {valid}")
        if self.typical is not None:
            parts.append(f"physiological: {self.typical_text()}")
        return "\n".join(parts)


def format_number(x: float) -> str:
    """A number as every message, tooltip and help table of the schema prints it (``%g``: ``0.0047``,
    ``1e+06``)."""
    return f"{x:g}"


MAX_NUMBER_TEXT = 100
"""Longest text accepted as a number in a cell (a 5000-digit entry is a paste accident)."""
MAX_EXCERPT = 60
"""Messages quote at most this many characters of a refused value."""


def excerpt(value: Any, limit: int = MAX_EXCERPT) -> str:
    """``repr`` of ``value`` cut to ``limit`` characters (with an ellipsis), for error messages."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def kind_of(value: Any) -> str:
    """What a value read from a file is, for error messages: "nothing (an empty value)", "the boolean
    true", "the number 3", "the text 'x'", "a list", "a mapping"."""
    if value is None:
        return "nothing (an empty value)"
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, int | float):
        return f"the number {excerpt(value)}"
    if isinstance(value, str):
        return f"the text {excerpt(value)}"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, Mapping):
        return "a mapping"
    return f"{type(value).__name__} {excerpt(value)}"


_F, _C, _G, _M, _D = "first_level", "coefficient", "global", "muscle", "derived"

# key, symbol, unit, default, lower, upper, group, element, description, spec, kind, lower_open, upper_open
_TABLE: list[Param] = [
    # ---- first level (spec 1.4) ----
    Param(
        "name", "Name", "", "", None, None, _F, "", "Fibre-type name (unique in the database)", "1.4", "str"
    ),
    Param(
        "rank",
        "Recruitment rank",
        "",
        0,
        0,
        1000000,
        _F,
        "",
        "Recruitment rank: lower ranks are recruited first (ties keep column order)",
        "1.4, 4.2",
        "int",
        reason="orders recruitment; ranks above 10^6 are typing errors",
    ),
    Param(
        "v_half_l0_per_s",
        "V0.5",
        "L0/s",
        0.0,
        -1000.0,
        0.0,
        _F,
        "",
        "Shortening velocity at which FV = 0.5 (negative); recomputed as Vmax/(cV0+cV1+2)",
        "1.4, 2.2, 2.5",
        upper_open=True,
        reason="a shortening velocity (negative); recomputed from Vmax/(cV0+cV1+2)",
        typical=(-10.0, -0.2),
    ),
    Param(
        "f_half_pps",
        "f0.5",
        "pps",
        0.0,
        0.1,
        1000.0,
        _F,
        "",
        "Firing frequency giving half-maximal tetanic force (positive)",
        "1.4, 2.3",
        reason="divides every firing frequency (units of f0.5)",
        typical=(2.0, 100.0),
    ),
    Param(
        "fmin_f05",
        "fmin",
        "f0.5",
        0.5,
        0.0,
        100.0,
        _F,
        "",
        "Firing frequency at recruitment, in units of f0.5",
        "1.4, 4.4",
        reason="a firing frequency; must stay below fmax",
        typical=(0.1, 1.5),
    ),
    Param(
        "fmax_f05",
        "fmax",
        "f0.5",
        2.0,
        0.0,
        100.0,
        _F,
        "",
        "Firing frequency at full activation (U = 1), in units of f0.5",
        "1.4, 4.4",
        lower_open=True,
        reason="a firing frequency above fmin",
        typical=(1.0, 5.0),
    ),
    Param(
        "comments", "Comments", "", "", None, None, _F, "", "Free text (source of the values)", "1.4", "str"
    ),
    # ---- coefficients (spec 1.1, 1.3; defaults = human S, erratum Table 1) ----
    Param(
        "omega",
        "ω",
        "",
        1.12,
        0.01,
        100.0,
        _C,
        "FL",
        "Width of the force-length curve",
        "1.1.4, 2.1",
        reason="divides (L^β − 1) in FL",
        typical=(0.3, 3.0),
    ),
    Param(
        "beta",
        "β",
        "",
        2.3,
        0.01,
        50.0,
        _C,
        "FL",
        "Skewness of the force-length curve",
        "1.1.4",
        reason="an exponent of L in FL (beyond 50, L^β overflows within the muscle's range)",
        typical=(0.5, 5.0),
    ),
    Param(
        "rho",
        "ρ",
        "",
        1.62,
        0.01,
        50.0,
        _C,
        "FL",
        "Roundness of the force-length curve",
        "1.1.4",
        reason="an exponent in FL (> 0 for a curve that falls away from L0)",
        typical=(0.5, 5.0),
    ),
    Param(
        "vmax_l0_per_s",
        "Vmax",
        "L0/s",
        -7.88,
        -1000.0,
        0.0,
        _C,
        "FV",
        "Maximal shortening velocity (negative)",
        "1.1.5, 2.2",
        upper_open=True,
        reason="FV reaches 0 at V = Vmax, a shortening velocity (negative)",
        typical=(-25.0, -1.0),
    ),
    Param(
        "cv0",
        "cV0",
        "",
        5.88,
        -1000.0,
        1000.0,
        _C,
        "FV",
        "Shortening FV curvature, constant term",
        "1.1.5",
        reason="an FV curvature term; |cV0| <= 1000",
        typical=(-10.0, 20.0),
    ),
    Param(
        "cv1",
        "cV1",
        "",
        0.0,
        -1000.0,
        1000.0,
        _C,
        "FV",
        "Shortening FV curvature, length term",
        "1.1.5",
        reason="an FV curvature term; |cV1| <= 1000",
        typical=(-10.0, 20.0),
    ),
    Param(
        "av0",
        "aV0",
        "",
        -4.7,
        -1000.0,
        1000.0,
        _C,
        "FV",
        "Lengthening FV, constant term",
        "1.1.5",
        reason="a lengthening FV term; |aV0| <= 1000",
        typical=(-20.0, 20.0),
    ),
    Param(
        "av1",
        "aV1",
        "",
        8.41,
        -1000.0,
        1000.0,
        _C,
        "FV",
        "Lengthening FV, linear length term",
        "1.1.5",
        reason="a lengthening FV term; |aV1| <= 1000",
        typical=(-20.0, 20.0),
    ),
    Param(
        "av2",
        "aV2",
        "",
        -5.34,
        -1000.0,
        1000.0,
        _C,
        "FV",
        "Lengthening FV, quadratic length term",
        "1.1.5",
        reason="a lengthening FV term; |aV2| <= 1000",
        typical=(-20.0, 20.0),
    ),
    Param(
        "bv_l0_per_s",
        "bV",
        "L0/s",
        0.35,
        0.001,
        100.0,
        _C,
        "FV",
        "Lengthening FV velocity scale",
        "1.1.5, 2.2",
        reason="divides (bV + V) in the lengthening FV",
        typical=(0.05, 5.0),
    ),
    Param(
        "af",
        "af",
        "",
        0.56,
        0.001,
        100.0,
        _C,
        "Af",
        "Activation-frequency scale",
        "1.1.6",
        reason="divides Y·S·f_eff/(af·nf) in Af",
        typical=(0.1, 2.0),
    ),
    Param(
        "nf0",
        "nf0",
        "",
        2.1,
        0.01,
        100.0,
        _C,
        "Af",
        "Activation-frequency exponent at L_eff = 1",
        "1.1.6",
        reason="the Af exponent at L_eff = 1 (> 0)",
        typical=(0.5, 10.0),
    ),
    Param(
        "nf1",
        "nf1",
        "",
        5.0,
        -100.0,
        100.0,
        _C,
        "Af",
        "Length dependence of the Af exponent",
        "1.1.6",
        reason="the length dependence of the Af exponent; |nf1| <= 100",
        typical=(-10.0, 20.0),
    ),
    Param(
        "tl_ms",
        "TL",
        "ms",
        0.088,
        0.0001,
        10000.0,
        _C,
        "L_eff",
        "Effective-length time constant (Table 1's 0.088 is in ms, not s)",
        "1.1.7, 7.2",
        reason="divides dL_eff/dt",
        typical=(0.01, 10.0),
    ),
    Param(
        "as1",
        "aS1",
        "",
        1.0,
        0.0,
        10.0,
        _C,
        "sag",
        "Sag target below f_eff 0.1",
        "1.1.8",
        reason="the sag target S multiplies the Af argument",
        typical=(0.5, 2.0),
    ),
    Param(
        "as2",
        "aS2",
        "",
        1.0,
        0.0,
        10.0,
        _C,
        "sag",
        "Sag target at f_eff >= 0.1",
        "1.1.8",
        reason="the sag target S multiplies the Af argument",
        typical=(0.5, 2.0),
    ),
    Param(
        "ts_ms",
        "TS",
        "ms",
        1.0,
        0.0,
        100000.0,
        _C,
        "sag",
        "Sag time constant (unused when aS1 = aS2; 1.0 is VM's placeholder)",
        "1.1.8, 7.11",
        reason="divides dS/dt (> 0 where aS1 ≠ aS2)",
        typical=(1.0, 500.0),
    ),
    Param(
        "cy",
        "cY",
        "",
        0.35,
        0.0,
        1.0,
        _C,
        "yield",
        "Yield depth (0 = no yield)",
        "1.1.9",
        reason="the yield depth: Y stays in [1 − cY, 1]",
    ),
    Param(
        "vy_l0_per_s",
        "VY",
        "L0/s",
        0.1,
        0.0,
        100.0,
        _C,
        "yield",
        "Yield velocity scale",
        "1.1.9",
        reason="divides |V| in the yield target (> 0 where cY ≠ 0)",
        typical=(0.01, 10.0),
    ),
    Param(
        "ty_ms",
        "TY",
        "ms",
        200.0,
        0.0,
        100000.0,
        _C,
        "yield",
        "Yield time constant (unused when cY = 0)",
        "1.1.9, 7.11",
        reason="divides dY/dt (> 0 where cY ≠ 0)",
        typical=(1.0, 1000.0),
    ),
    Param(
        "tf1_ms",
        "Tf1",
        "ms",
        34.3,
        0.01,
        10000.0,
        _C,
        "rise/fall",
        "Rise time constant, length term",
        "1.1.10, 2.3",
        reason="divides the rise dynamics",
        typical=(1.0, 500.0),
    ),
    Param(
        "tf2_ms",
        "Tf2",
        "ms",
        22.7,
        0.0,
        10000.0,
        _C,
        "rise/fall",
        "Rise time constant, frequency term",
        "1.1.10, 2.3",
        reason="adds to the rise time constant",
        typical=(1.0, 500.0),
    ),
    Param(
        "tf3_ms",
        "Tf3",
        "ms",
        47.0,
        0.01,
        10000.0,
        _C,
        "rise/fall",
        "Fall time constant, constant term",
        "1.1.10, 2.3",
        reason="divides the fall dynamics",
        typical=(1.0, 500.0),
    ),
    Param(
        "tf4_ms",
        "Tf4",
        "ms",
        25.2,
        0.0,
        10000.0,
        _C,
        "rise/fall",
        "Fall time constant, Af term",
        "1.1.10, 2.3",
        reason="adds to the fall time constant",
        typical=(1.0, 500.0),
    ),
    Param(
        "ch0",
        "ch0",
        "",
        1.01,
        -1000000.0,
        1000000.0,
        _C,
        "energy",
        "Energy-rate constant (unused; scaled with V0.5)",
        "1.3, 2.2, 2.5",
        reason="unused by the dynamics; |ch0| <= 10^6",
    ),
    Param(
        "ch1",
        "ch1",
        "",
        0.38,
        -1000000.0,
        1000000.0,
        _C,
        "energy",
        "Energy-rate constant (unused)",
        "1.3, 2.5",
        reason="unused by the dynamics; |ch1| <= 10^6",
    ),
    Param(
        "ch2",
        "ch2",
        "",
        0.43,
        -1000000.0,
        1000000.0,
        _C,
        "energy",
        "Energy-rate constant (unused)",
        "1.3, 2.5",
        reason="unused by the dynamics; |ch2| <= 10^6",
    ),
    Param(
        "ch3",
        "ch3",
        "",
        0.31,
        -1000000.0,
        1000000.0,
        _C,
        "energy",
        "Energy-rate constant (unused; scaled with V0.5)",
        "1.3, 2.2, 2.5",
        reason="unused by the dynamics; |ch3| <= 10^6",
    ),
    # ---- globals (spec 1.3, 1.4; defaults = feline generic) ----
    Param(
        "sarcomere_length_um",
        "Optimal sarcomere length",
        "µm",
        2.4,
        0.1,
        10.0,
        _G,
        "general",
        "Sarcomere length at L0; changing it offers to rescale FL and FPE2",
        "1.3, 2.1",
        reason="a length (the sarcomere-length scaling divides by it)",
        typical=(1.5, 4.0),
    ),
    Param(
        "specific_tension_n_per_cm2",
        "Specific tension",
        "N/cm²",
        31.8,
        0.1,
        1000.0,
        _G,
        "general",
        "Maximal isometric stress: F0 = PCSA * specific tension",
        "1.3, 3.2",
        reason="F0 = PCSA · specific tension must be a positive, finite force",
        typical=(10.0, 100.0),
    ),
    Param(
        "viscosity_f0_s_per_l0",
        "η",
        "F0·s/L0",
        0.01,
        0.0,
        10.0,
        _G,
        "FPE1",
        "Passive viscosity (0.01 per the erratum)",
        "1.1.2, 1.5",
        reason="a damping (>= 0)",
        typical=(0.0, 0.1),
    ),
    Param(
        "c1",
        "c1",
        "",
        23.0,
        0.0,
        10000.0,
        _G,
        "FPE1",
        "Passive fascicle stiffness scale",
        "1.1.2",
        reason="a stiffness scale (>= 0)",
        typical=(1.0, 100.0),
    ),
    Param(
        "k1",
        "k1",
        "",
        0.046,
        0.0001,
        100.0,
        _G,
        "FPE1",
        "Passive fascicle curvature",
        "1.1.2",
        reason="divides (L/Lmax − Lr1) in FPE1",
        typical=(0.005, 0.5),
    ),
    Param(
        "lr1",
        "Lr1",
        "Lmax",
        1.17,
        -10.0,
        10.0,
        _G,
        "FPE1",
        "Passive fascicle rest length (units of Lmax)",
        "1.1.2",
        reason="a rest length in Lmax; |Lr1| <= 10",
        typical=(0.8, 2.0),
    ),
    Param(
        "c2",
        "c2",
        "",
        -0.02,
        -100.0,
        0.0,
        _G,
        "FPE2",
        "Thick-filament compression scale (negative)",
        "1.1.3",
        reason="a compression scale (negative or 0)",
        typical=(-1.0, 0.0),
    ),
    Param(
        "k2",
        "k2",
        "",
        -18.7,
        -1000.0,
        1000.0,
        _G,
        "FPE2",
        "Thick-filament compression curvature (negative)",
        "1.1.3, 2.1",
        reason="an exponent scale; |k2| <= 1000 keeps exp(k2·(L − Lr2)) finite",
        typical=(-50.0, -1.0),
    ),
    Param(
        "lr2",
        "Lr2",
        "L0",
        0.79,
        0.0,
        10.0,
        _G,
        "FPE2",
        "Length below which thick filaments compress",
        "1.1.3, 2.1",
        reason="a length in L0",
        typical=(0.5, 1.0),
    ),
    Param(
        "ct",
        "cT",
        "",
        27.8,
        0.01,
        10000.0,
        _G,
        "FSE",
        "Tendon stiffness scale",
        "1.1.1",
        reason="the tendon stiffness scale (the initial state and the block divide by it)",
        typical=(5.0, 100.0),
    ),
    Param(
        "kt",
        "kT",
        "",
        0.0047,
        1e-05,
        10.0,
        _G,
        "FSE",
        "Tendon curvature",
        "1.1.1",
        reason="divides (LT − LrT) in FSE",
        typical=(0.001, 0.05),
    ),
    Param(
        "lrt",
        "LrT",
        "L0T",
        0.964,
        0.01,
        2.0,
        _G,
        "FSE",
        "Tendon rest length (units of L0T)",
        "1.1.1",
        reason="a rest length in L0T",
        typical=(0.8, 1.0),
    ),
    # ---- muscle columns (spec 3.1) ----
    Param(
        "name",
        "Muscle name",
        "",
        "",
        None,
        None,
        _M,
        "",
        "Muscle name (unique; block search key)",
        "3.1",
        "str",
    ),
    Param(
        "mass_g",
        "Muscle mass",
        "g",
        0.0,
        0.0001,
        100000.0,
        _M,
        "",
        "Muscle mass",
        "3.1, 3.2",
        reason="sets the moving mass (half the muscle mass) and the PCSA",
    ),
    Param(
        "l0_cm",
        "Fascicle L0",
        "cm",
        0.0,
        0.01,
        100.0,
        _M,
        "",
        "Optimal fascicle length",
        "3.1, 3.2",
        reason="divides every fascicle length",
    ),
    Param(
        "l0t_cm",
        "Tendon L0T",
        "cm",
        0.0,
        0.01,
        200.0,
        _M,
        "",
        "Tendon + aponeurosis length at F0",
        "3.1, 3.2",
        reason="divides the tendon length",
    ),
    Param(
        "path_lmax_cm",
        "Whole muscle Lmax",
        "cm",
        0.0,
        0.01,
        500.0,
        _M,
        "",
        "Maximal musculotendon path length at the anatomical limit",
        "3.1, 3.2",
        reason="a path length that must exceed the tendon",
    ),
    Param(
        "ur",
        "Ur",
        "",
        0.8,
        0.01,
        1.0,
        _M,
        "",
        "Activation at which all units are recruited",
        "3.1, 4.3, 7.14",
        upper_open=True,
        reason="Ur = 1 divides by zero in the frequency envelope; "
        "below 0.01 all units recruit within 1 % activation",
        typical=(0.3, 0.95),
    ),
    # ---- derived, never stored (spec 3.2) ----
    Param("pcsa_cm2", "Muscle PCSA", "cm²", 0.0, None, None, _D, "", "mass / (1.06 g/cm³ · L0)", "3.2"),
    Param("f0_n", "Muscle F0", "N", 0.0, None, None, _D, "", "PCSA · specific tension", "3.2"),
    Param(
        "fascicle_lmax_l0",
        "Fascicle Lmax",
        "L0",
        0.0,
        0.0,
        5.0,
        _D,
        "",
        "(Lpath − L0T·LT*) / L0, fascicles at Lmax when the path is at its maximum",
        "3.2",
        lower_open=True,
        reason="normalises FPE1; the path must be longer than the tendon",
        typical=(1.0, 1.6),
    ),
]


class ParamList(tuple[Param, ...]):
    """An ordered tuple of :class:`Param`; ``"key" in lst`` also works, ``lst.keys`` lists the keys."""

    def __contains__(self, item: object) -> bool:
        if isinstance(item, str):
            return any(p.key == item for p in self)
        return tuple.__contains__(self, item)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(p.key for p in self)

    def get(self, key: str) -> Param:
        for p in self:
            if p.key == key:
                return p
        raise KeyError(key)


FIRST_LEVEL = ParamList(p for p in _TABLE if p.group == _F)
COEFFICIENTS = ParamList(p for p in _TABLE if p.group == _C)
GLOBALS = ParamList(p for p in _TABLE if p.group == _G)
MUSCLE_COLUMNS = ParamList(p for p in _TABLE if p.group == _M)
DERIVED_COLUMNS = ParamList(p for p in _TABLE if p.group == _D)

#: Every fibre-type key (first level then coefficients), in sheet order.
FIBER_TYPE_KEYS: tuple[str, ...] = FIRST_LEVEL.keys + COEFFICIENTS.keys
#: Global keys that are numbers (``comments`` is stored with the globals as free text too).
GLOBAL_NUMERIC_KEYS: tuple[str, ...] = GLOBALS.keys
#: Coefficients by element, in sheet order (for the coefficient sheet's group headers).
ELEMENTS: dict[str, tuple[str, ...]] = {}
for _p in COEFFICIENTS:
    ELEMENTS.setdefault(_p.element, ())
    ELEMENTS[_p.element] += (_p.key,)

#: Lookup by key. "name" appears both as a fibre-type and a muscle column; ``PARAMS["name"]`` is the
#: fibre-type one, ``MUSCLE_COLUMNS.get("name")`` the muscle one (identical rules).
PARAMS: dict[str, Param] = {}
for _p in _TABLE:
    PARAMS.setdefault(_p.key, _p)
#: Global free-text field (stored inside ``globals`` in files).
GLOBAL_COMMENTS_KEY = "comments"


def param(key: str, group: str | None = None) -> Param:
    """Return the schema row for ``key`` (in ``group`` if given, for the shared key ``name``).

    Raises
    ------
    KeyError
        With a message listing nothing but the unknown key.
    """
    if group is not None:
        for p in _TABLE:
            if p.key == key and p.group == group:
                return p
        raise KeyError(f"no parameter {key!r} in group {group!r}")
    try:
        return PARAMS[key]
    except KeyError:
        raise KeyError(f"unknown parameter key {key!r}") from None


def parse_value(key: str, value: Any, group: str | None = None) -> float | int | str:
    """Convert user input (cell text or number) for ``key`` to its typed value and check its bounds.

    Parameters
    ----------
    key : str
        Schema key.
    value : str or float or int
        Text typed in a cell, or a number.
    group : str, optional
        Schema group, only needed to disambiguate ``name``.

    Returns
    -------
    float or int or str
        Python ``float`` for float parameters, ``int`` for int parameters, stripped ``str`` for text.

    Raises
    ------
    ValueError
        With a user-readable message naming the value, the valid range and the reason, e.g.
        ``"f0.5 must be in (0, 1000] pps, got -3: divides every firing frequency (units of f0.5)"``.
    """
    p = param(key, group)
    if p.kind == "str":
        if not isinstance(value, str):
            raise ValueError(f"{p.symbol} must be text, got {excerpt(value)}")
        return value if key == "comments" else value.strip()
    if isinstance(value, bool):
        raise ValueError(f"{p.symbol} must be a number, got {excerpt(value)}")
    if isinstance(value, str):
        text = value.strip()
        try:
            number = float(text) if len(text) <= MAX_NUMBER_TEXT else math.nan
        except ValueError:
            raise ValueError(f"{p.symbol} must be a number, got {excerpt(value)}") from None
        if len(text) > MAX_NUMBER_TEXT:
            raise ValueError(f"{p.symbol} must be a number of at most {MAX_NUMBER_TEXT} characters")
    else:
        try:
            number = float(value)  # int, float, numpy scalars
        except OverflowError:
            raise ValueError(f"{p.symbol} must be a finite number, got {excerpt(value)}") from None
        except (TypeError, ValueError):
            raise ValueError(f"{p.symbol} must be a number, got {excerpt(value)}") from None
    if not math.isfinite(number):
        raise ValueError(f"{p.symbol} must be a finite number, got {excerpt(value)}")
    if p.kind == "int":
        if number != int(number):
            raise ValueError(f"{p.symbol} must be a whole number, got {excerpt(value)}")
        result: float | int = int(number)
    else:
        result = number
    if not p.in_bounds(result):
        raise ValueError(p.bound_error(result))
    return result


BOUNDS_BEGIN = "<!-- valid ranges: generated by vm_studio.model.schema.write_bounds_help() -->"
BOUNDS_END = "<!-- end of generated valid ranges -->"


def bounds_markdown() -> str:
    """The help's table of valid and physiological ranges, generated from this table so that the two
    cannot drift (a test compares ``resources/help/parameters.md`` with it)."""
    names = {_F: "fibre type", _C: "coefficient", _G: "global", _M: "muscle", _D: "derived"}
    lines = [
        BOUNDS_BEGIN,
        "",
        "## Valid and physiological ranges",
        "",
        "A value outside the valid range is an error (the cell refuses it, `vm-studio check` reports it,",
        "and nothing simulates or exports with it); a value inside it but outside the physiological range",
        "is legal and shown as a warning in the issue list.",
        "",
        "| Key | Symbol | Kind | Valid | Physiological | Why the bounds |",
        "|---|---|---|---|---|---|",
    ]
    for p in _TABLE:
        if p.kind == "str" or (p.lower is None and p.upper is None):
            continue
        cells = (
            f"`{p.key}`",
            p.symbol,
            names[p.group],
            p.valid_text(),
            p.typical_text() or "-",
            p.reason,
        )
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", BOUNDS_END]
    return "\n".join(lines) + "\n"


def write_bounds_help(path: str = "resources/help/parameters.md") -> None:
    """Replace (or append) the generated section of the help page at ``path``:
    ``python -c "from vm_studio.model.schema import write_bounds_help; write_bounds_help()"``."""
    from pathlib import Path

    page = Path(path)
    text = page.read_text(encoding="utf-8")
    if BOUNDS_BEGIN in text:
        head, rest = text.split(BOUNDS_BEGIN, 1)
        tail = rest.split(BOUNDS_END, 1)[1].lstrip("\n")
        text = head + bounds_markdown() + ("\n" + tail if tail else "")
    else:
        text = text.rstrip("\n") + "\n\n" + bounds_markdown()
    page.write_text(text, encoding="utf-8")
