"""Column layout of the kernel's flat arrays, from one table (:data:`TABLE`).

Every array is [row, column] with rows = muscles (mpar, mstate), fibre types (tpar, tstate) or motor
units (upar, ustate). :data:`TABLE` declares each array's columns in order, with where a parameter
column is filled from (the BlockParameters field, global or type key that ``pack.py`` copies in) and
what a state column holds. The constants below (``S_L``, ``T_TF1``, ``N_MSTATE``, ...) are generated
from it by :func:`generated_source` (``python -m vm_studio.core.kernel.layout`` rewrites them; a test
fails when they differ), so that numba sees plain integer globals and readers see every column. Besides
the columns: the recruitment-mode and scheme codes.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import cast

#: A column: (NAME, source, description). ``source``: for mpar the BlockParameters field or global key
#: (``"="`` where pack.py computes it), for tpar the BlockParameters type key (``"="`` computed), for
#: upar ``"T_<NAME>"`` = a copy of that tpar column (``"="`` computed); ``""`` for state columns.
#: ``("SAVED", n)`` after a block of columns: the first n columns are the state a refined step restores
#: (``N_<ARRAY>_SAVED``); ``("SAVE", "")``: a span of that many columns holding their copy (``<P>_SAVE``).
TABLE = (
    ("mpar", "M", "muscle parameters (mpar[m, :])", (
        ("F0", "f0_n", "maximal isometric force F0 (N)"),
        ("L0", "l0_m", "optimal fascicle length L0 (m)"),
        ("L0T", "l0t_m", "tendon length at F0, L0T (m)"),
        ("MASS", "moving_mass_kg", "moving mass, half the muscle mass (kg; spec 5.3)"),
        ("LMAX", "fascicle_lmax_l0", "fascicle length at the maximal path length (L0)"),
        ("ETA", "viscosity_f0_s_per_l0", "CE viscosity (F0 s/L0)"),
        ("C1", "c1", "FPE1 c1"), ("K1", "k1", "FPE1 k1"), ("LR1", "lr1", "FPE1 Lr1"),
        ("C2", "c2", "FPE2 c2"), ("K2", "k2", "FPE2 k2"), ("LR2", "lr2", "FPE2 Lr2"),
        ("CT", "ct", "FSE cT"), ("KT", "kt", "FSE kT"), ("LRT", "lrt", "FSE LrT"),
        ("MODE", "=", "recruitment mode code (MODE_CODES)"),
        ("K", "=", "F0 / (m L0): dV/dt [L0/s^2] = K (FSE - FCE) [F0] (spec 5.3)"),
    )),
    ("tpar", "T", "fibre-type parameters (tpar[t, :])", (
        ("OMEGA", "omega", "FL omega"), ("BETA", "beta", "FL beta"), ("RHO", "rho", "FL rho"),
        ("VMAX", "vmax_l0_per_s", "FV Vmax (L0/s)"), ("CV0", "cv0", "FV cv0"), ("CV1", "cv1", "FV cv1"),
        ("AV0", "av0", "FV av0"), ("AV1", "av1", "FV av1"), ("AV2", "av2", "FV av2"),
        ("BV", "bv_l0_per_s", "FV bv (L0/s)"),
        ("AF", "af", "Af af"), ("NF0", "nf0", "Af nf0"), ("NF1", "nf1", "Af nf1"),
        ("TL", "tl_s", "L_eff TL (s)"),
        ("AS1", "as1", "sag aS1"), ("AS2", "as2", "sag aS2"), ("TS", "ts_s", "sag TS (s)"),
        ("CY", "cy", "yield cY"), ("VY", "vy_l0_per_s", "yield VY (L0/s)"), ("TY", "ty_s", "yield TY (s)"),
        ("TF1", "tf1_s", "rise/fall Tf1 (s)"), ("TF2", "tf2_s", "rise/fall Tf2 (s)"),
        ("TF3", "tf3_s", "rise/fall Tf3 (s)"), ("TF4", "tf4_s", "rise/fall Tf4 (s)"),
        ("FMIN", "fmin_f05", "natural firing at recruitment (f0.5)"),
        ("FMAX", "fmax_f05", "natural firing at full activation (f0.5)"),
        ("FHALF", "f_half_pps", "f0.5 (pps)"),
        ("SAG_ON", "=", "1.0 when the sag element is present (aS1 != aS2; spec 1.1 item 8)"),
        ("YIELD_ON", "=", "1.0 when the yield element is present (cY != 0; spec 1.1 item 9)"),
    )),
    ("upar", "U", "unit parameters (upar[u, :]; the unit's type index is the int64 array utype)", (
        ("PCSA", "=", "the unit's fraction of the muscle's PCSA"),
        ("THRESHOLD", "=", "recruitment threshold (activation U)"),
        ("FSLOPE", "=", "natural envelope slope (fmax - fmin) / (1 - threshold), f0.5 per U (0 if >= 1)"),
        # copies of the unit's type coefficients: the "ros2" unit loops read every operand from a
        # contiguous column (upar is Fortran-ordered) and vectorise
        ("TF1", "T_TF1", "copy of Tf1 (s)"), ("TF2", "T_TF2", "copy of Tf2 (s)"),
        ("TF3", "T_TF3", "copy of Tf3 (s)"), ("TF4", "T_TF4", "copy of Tf4 (s)"),
        ("FMIN", "T_FMIN", "copy of fmin (f0.5)"),
        ("INV_FHALF", "=", "1 / f0.5 of the unit's type (1/pps)"),
        ("TL", "T_TL", "copy of TL (s)"),
        ("AS1", "T_AS1", "copy of aS1"), ("AS2", "T_AS2", "copy of aS2"), ("TS", "T_TS", "copy of TS (s)"),
        ("SAG_ON", "T_SAG_ON", "copy of the sag switch"),
        ("AF", "T_AF", "copy of af"), ("NF0", "T_NF0", "copy of nf0"), ("NF1", "T_NF1", "copy of nf1"),
    )),
    ("mstate", "S", "muscle state (mstate[m, :])", (
        ("L", "", "fascicle length (L0)"),
        ("V", "", "fascicle velocity (L0/s)"),
        ("UEFF", "", "filtered activation U_eff of the natural-continuous mode"),
        ("UPREV", "", "activation of the last tick (the next step starts from it)"),
        ("PPREV", "", "path length of the last tick (m)"),
        ("STIMPREV", "", "FES stimulus of the last tick (pps)"),
        ("FORCE_F0", "", "tendon force at the last tick (F0)"),
        ("FCE_F0", "", "CE force at the last tick (F0)"),
        ("G", "", "ROS2 cache: net force G = FSE - FCE at the current state (F0)"),
        ("GL", "", "ROS2 cache: dG/dL"), ("GV", "", "ROS2 cache: dG/dV"), ("GP", "", "ROS2 cache: dG/dP"),
        ("P1", "", "ROS2 cache: FPE1 (elastic part) at the current state"),
        ("P1L", "", "ROS2 cache: dFPE1/dL"), ("P1LL", "", "ROS2 cache: d2FPE1/dL2"),
        ("SAVED", 15, ""),
        ("ERR_L", "", "ROS2 embedded error estimate of the last step in L (L0; sum over its sub-steps)"),
        ("ERR_V", "", "ROS2 embedded error estimate of the last step in V (L0/s)"),
        ("NSUB", "", "sub-steps of the last step (auto: 1 = not refined; else: 0, or redone as implausible)"),
        ("NMECH", "", "mechanics sub-steps of the last Rosenbrock call (1 = one step)"),
        ("FSE_LT", "", "dFSE/dLT at the end of the last Rosenbrock call (F0 per L0T; for auto)"),
        ("SAVE", "", "copy of the saved columns at the start of the step (error control)"),
    )),
    ("ustate", "X", "unit state (ustate[u, :], Fortran-ordered: a column is contiguous over the units)", (
        ("FINT", "", "f_int"), ("FEFF", "", "f_eff"), ("LEFF", "", "L_eff"), ("SAG", "", "sag S"),
        ("AF", "", "Af"), ("FENV", "", "f_env at the last tick"), ("YIELD", "", "yield Y"),
        ("AFPREV", "", "Af one step back (mid-step extrapolation)"),
        ("SAVED", 8, ""),
        # "ros2" scratch: the inputs of the unit's muscle broadcast to its units for the vectorised loops
        ("IN_U0", "", "scratch: activation at step start"), ("IN_U1", "", "scratch: activation at step end"),
        ("IN_S0", "", "scratch: stimulus at step start"), ("IN_S1", "", "scratch: stimulus at step end"),
        ("IN_L", "", "scratch: L_n"), ("IN_V", "", "scratch: V_n"),
        ("IN_MODE", "", "scratch: recruitment mode"),
        ("IN_STEP", "", "scratch: 1.0 if the unit is advanced in this call"),
        ("IN_ESAG", "", "scratch: the type's sag factor of the step"),
        ("IN_YEND", "", "scratch: the type's end-of-step yield"),
        ("SLOW", "", "scratch: 1.0 where the unit takes the full exact update"),
        # "ros2" mechanics lanes: rows indexed by MUSCLE (ML_*) or by fibre TYPE (TL_*), not by unit, so
        # that the step's transcendentals run in loops over contiguous columns (unit_rows gives ustate at
        # least as many rows as muscles and types)
        ("ML_NSUB", "", "muscle lane: mechanics sub-steps of the step (0: not advanced in this call)"),
        ("ML_PRE", "", "muscle lane: 1.0 if the muscle takes part in the current round (a sub-step)"),
        ("ML_CLIP", "", "muscle lane: 1.0 if F_CE is clipped at 0 at the current sub-step's start"),
        ("ML_FT", "", "muscle lane: d(K G)/dt at fixed (L, V) over the step (L0/s^3)"),
        ("ML_XSE2", "", "muscle lane: FSE's softplus argument at the second stage"),
        ("ML_SP2", "", "muscle lane: softplus of ML_XSE2"),
        ("ML_L", "", "muscle lane: L at the sub-step's end point (L0)"),
        ("ML_V", "", "muscle lane: V at the sub-step's end point (L0/s)"),
        ("ML_DL", "", "muscle lane: embedded error in L of the sub-step (L0)"),
        ("ML_DV", "", "muscle lane: embedded error in V of the sub-step (L0/s)"),
        ("ML_ON", "", "muscle lane: 1.0 if the CE force is positive at the second stage"),
        ("ML_XSE", "", "muscle lane: FSE's softplus argument at the end point"),
        ("ML_X1", "", "muscle lane: FPE1's softplus argument at the end point"),
        ("ML_SP", "", "muscle lane: softplus of ML_XSE"), ("ML_LG", "", "muscle lane: logistic of ML_XSE"),
        ("ML_SP1", "", "muscle lane: softplus of ML_X1"), ("ML_LG1", "", "muscle lane: logistic of ML_X1"),
        ("TL_L", "", "type lane: L at the end point of the type's muscle (L0)"),
        ("TL_OMEGA", "", "type lane: copy of omega"), ("TL_BETA", "", "type lane: copy of beta"),
        ("TL_RHO", "", "type lane: copy of rho"),
        ("TL_FL", "", "type lane: FL at TL_L"), ("TL_FLL", "", "type lane: dFL/dL at TL_L"),
        ("SAVE", "", "copy of the saved columns at the start of the step (error control)"),
    )),
    ("tstate", "Y", "fibre-type state and scratch (tstate[t, :])", (
        ("YIELD", "", "yield Y of the type"), ("A", "", "A_t = sum of PCSA x Af over the type's units"),
        ("TARGET", "", "yield target of the step"), ("EHALF", "", "exp(-dt / 2 TY) of the step"),
        ("ANEW", "", "A_t at the end of the step"),
        ("ESAG", "", "ROS2: exp(-dt / TS) of the step"),
        ("GA", "", "ROS2 cache: dFCE/dA_t = FL FV + FPE2 (F0)"),
        ("FL", "", "ROS2 cache: FL at the current state"), ("FLL", "", "ROS2 cache: dFL/dL"),
        ("DT", "", "the dt that EHALF / ESAG belong to"),
        ("ASUB", "", "ROS2: A_t at the end of the current mechanics sub-step"),
        ("SAVED", 11, ""),
        ("SAVE", "", "copy of the saved columns at the start of the step (error control)"),
    )),
)  # fmt: skip

#: The arrays' N_<...> names (number of columns) and their saved-column counts.
_TOTALS = {
    "mpar": "N_MPAR", "tpar": "N_TPAR", "upar": "N_UPAR",
    "mstate": "N_MSTATE", "ustate": "N_USTATE_ALL", "tstate": "N_TSTATE",
}  # fmt: skip
_SAVED = {"mstate": "N_MSTATE_SAVED", "ustate": "N_USTATE", "tstate": "N_TSTATE_SAVED"}


def columns() -> dict[str, int]:
    """Every constant of the layout (name -> column index or count), from :data:`TABLE`."""
    out: dict[str, int] = {}
    for array, prefix, _title, cols in TABLE:
        index = 0
        saved = 0
        for name, source, _text in cols:
            if name == "SAVED":
                saved = int(source)
                assert saved == index, (array, saved, index)
                out[_SAVED[array]] = saved
                continue
            out[f"{prefix}_{name}"] = index
            index += saved if name == "SAVE" else 1
        out[_TOTALS[array]] = index
    return out


def sources(array: str) -> dict[str, str]:
    """Column name -> source of the parameter array ``array`` (see :data:`TABLE`)."""
    for name, prefix, _title, cols in TABLE:
        if name == array:
            return {f"{prefix}_{c}": cast(str, s) for c, s, _t in cols if c not in ("SAVED", "SAVE")}
    raise KeyError(array)


def generated_source() -> str:
    """The text of the generated block of this file."""
    values = columns()
    lines = []
    for array, prefix, title, cols in TABLE:
        lines.append(f"# {title}")
        for name, _source, text in cols:
            if name == "SAVED":
                key = _SAVED[array]
                lines.append(
                    f"{key} = {values[key]}  # columns 0..{key}-1: the state a refined step restores"
                )
                continue
            key = f"{prefix}_{name}"
            lines.append(f"{key} = {values[key]}  # {text}")
        lines.append(f"{_TOTALS[array]} = {values[_TOTALS[array]]}")
        lines.append("")
    return "\n".join(lines)


BEGIN = "# --- generated by generated_source() from TABLE: do not edit by hand"
END = "# --- end of generated layout"

# --- generated by generated_source() from TABLE: do not edit by hand
# muscle parameters (mpar[m, :])
M_F0 = 0  # maximal isometric force F0 (N)
M_L0 = 1  # optimal fascicle length L0 (m)
M_L0T = 2  # tendon length at F0, L0T (m)
M_MASS = 3  # moving mass, half the muscle mass (kg; spec 5.3)
M_LMAX = 4  # fascicle length at the maximal path length (L0)
M_ETA = 5  # CE viscosity (F0 s/L0)
M_C1 = 6  # FPE1 c1
M_K1 = 7  # FPE1 k1
M_LR1 = 8  # FPE1 Lr1
M_C2 = 9  # FPE2 c2
M_K2 = 10  # FPE2 k2
M_LR2 = 11  # FPE2 Lr2
M_CT = 12  # FSE cT
M_KT = 13  # FSE kT
M_LRT = 14  # FSE LrT
M_MODE = 15  # recruitment mode code (MODE_CODES)
M_K = 16  # F0 / (m L0): dV/dt [L0/s^2] = K (FSE - FCE) [F0] (spec 5.3)
N_MPAR = 17

# fibre-type parameters (tpar[t, :])
T_OMEGA = 0  # FL omega
T_BETA = 1  # FL beta
T_RHO = 2  # FL rho
T_VMAX = 3  # FV Vmax (L0/s)
T_CV0 = 4  # FV cv0
T_CV1 = 5  # FV cv1
T_AV0 = 6  # FV av0
T_AV1 = 7  # FV av1
T_AV2 = 8  # FV av2
T_BV = 9  # FV bv (L0/s)
T_AF = 10  # Af af
T_NF0 = 11  # Af nf0
T_NF1 = 12  # Af nf1
T_TL = 13  # L_eff TL (s)
T_AS1 = 14  # sag aS1
T_AS2 = 15  # sag aS2
T_TS = 16  # sag TS (s)
T_CY = 17  # yield cY
T_VY = 18  # yield VY (L0/s)
T_TY = 19  # yield TY (s)
T_TF1 = 20  # rise/fall Tf1 (s)
T_TF2 = 21  # rise/fall Tf2 (s)
T_TF3 = 22  # rise/fall Tf3 (s)
T_TF4 = 23  # rise/fall Tf4 (s)
T_FMIN = 24  # natural firing at recruitment (f0.5)
T_FMAX = 25  # natural firing at full activation (f0.5)
T_FHALF = 26  # f0.5 (pps)
T_SAG_ON = 27  # 1.0 when the sag element is present (aS1 != aS2; spec 1.1 item 8)
T_YIELD_ON = 28  # 1.0 when the yield element is present (cY != 0; spec 1.1 item 9)
N_TPAR = 29

# unit parameters (upar[u, :]; the unit's type index is the int64 array utype)
U_PCSA = 0  # the unit's fraction of the muscle's PCSA
U_THRESHOLD = 1  # recruitment threshold (activation U)
U_FSLOPE = 2  # natural envelope slope (fmax - fmin) / (1 - threshold), f0.5 per U (0 if >= 1)
U_TF1 = 3  # copy of Tf1 (s)
U_TF2 = 4  # copy of Tf2 (s)
U_TF3 = 5  # copy of Tf3 (s)
U_TF4 = 6  # copy of Tf4 (s)
U_FMIN = 7  # copy of fmin (f0.5)
U_INV_FHALF = 8  # 1 / f0.5 of the unit's type (1/pps)
U_TL = 9  # copy of TL (s)
U_AS1 = 10  # copy of aS1
U_AS2 = 11  # copy of aS2
U_TS = 12  # copy of TS (s)
U_SAG_ON = 13  # copy of the sag switch
U_AF = 14  # copy of af
U_NF0 = 15  # copy of nf0
U_NF1 = 16  # copy of nf1
N_UPAR = 17

# muscle state (mstate[m, :])
S_L = 0  # fascicle length (L0)
S_V = 1  # fascicle velocity (L0/s)
S_UEFF = 2  # filtered activation U_eff of the natural-continuous mode
S_UPREV = 3  # activation of the last tick (the next step starts from it)
S_PPREV = 4  # path length of the last tick (m)
S_STIMPREV = 5  # FES stimulus of the last tick (pps)
S_FORCE_F0 = 6  # tendon force at the last tick (F0)
S_FCE_F0 = 7  # CE force at the last tick (F0)
S_G = 8  # ROS2 cache: net force G = FSE - FCE at the current state (F0)
S_GL = 9  # ROS2 cache: dG/dL
S_GV = 10  # ROS2 cache: dG/dV
S_GP = 11  # ROS2 cache: dG/dP
S_P1 = 12  # ROS2 cache: FPE1 (elastic part) at the current state
S_P1L = 13  # ROS2 cache: dFPE1/dL
S_P1LL = 14  # ROS2 cache: d2FPE1/dL2
N_MSTATE_SAVED = 15  # columns 0..N_MSTATE_SAVED-1: the state a refined step restores
S_ERR_L = 15  # ROS2 embedded error estimate of the last step in L (L0; sum over its sub-steps)
S_ERR_V = 16  # ROS2 embedded error estimate of the last step in V (L0/s)
S_NSUB = 17  # sub-steps of the last step (auto: 1 = not refined; else: 0, or redone as implausible)
S_NMECH = 18  # mechanics sub-steps of the last Rosenbrock call (1 = one step)
S_FSE_LT = 19  # dFSE/dLT at the end of the last Rosenbrock call (F0 per L0T; for auto)
S_SAVE = 20  # copy of the saved columns at the start of the step (error control)
N_MSTATE = 35

# unit state (ustate[u, :], Fortran-ordered: a column is contiguous over the units)
X_FINT = 0  # f_int
X_FEFF = 1  # f_eff
X_LEFF = 2  # L_eff
X_SAG = 3  # sag S
X_AF = 4  # Af
X_FENV = 5  # f_env at the last tick
X_YIELD = 6  # yield Y
X_AFPREV = 7  # Af one step back (mid-step extrapolation)
N_USTATE = 8  # columns 0..N_USTATE-1: the state a refined step restores
X_IN_U0 = 8  # scratch: activation at step start
X_IN_U1 = 9  # scratch: activation at step end
X_IN_S0 = 10  # scratch: stimulus at step start
X_IN_S1 = 11  # scratch: stimulus at step end
X_IN_L = 12  # scratch: L_n
X_IN_V = 13  # scratch: V_n
X_IN_MODE = 14  # scratch: recruitment mode
X_IN_STEP = 15  # scratch: 1.0 if the unit is advanced in this call
X_IN_ESAG = 16  # scratch: the type's sag factor of the step
X_IN_YEND = 17  # scratch: the type's end-of-step yield
X_SLOW = 18  # scratch: 1.0 where the unit takes the full exact update
X_ML_NSUB = 19  # muscle lane: mechanics sub-steps of the step (0: not advanced in this call)
X_ML_PRE = 20  # muscle lane: 1.0 if the muscle takes part in the current round (a sub-step)
X_ML_CLIP = 21  # muscle lane: 1.0 if F_CE is clipped at 0 at the current sub-step's start
X_ML_FT = 22  # muscle lane: d(K G)/dt at fixed (L, V) over the step (L0/s^3)
X_ML_XSE2 = 23  # muscle lane: FSE's softplus argument at the second stage
X_ML_SP2 = 24  # muscle lane: softplus of ML_XSE2
X_ML_L = 25  # muscle lane: L at the sub-step's end point (L0)
X_ML_V = 26  # muscle lane: V at the sub-step's end point (L0/s)
X_ML_DL = 27  # muscle lane: embedded error in L of the sub-step (L0)
X_ML_DV = 28  # muscle lane: embedded error in V of the sub-step (L0/s)
X_ML_ON = 29  # muscle lane: 1.0 if the CE force is positive at the second stage
X_ML_XSE = 30  # muscle lane: FSE's softplus argument at the end point
X_ML_X1 = 31  # muscle lane: FPE1's softplus argument at the end point
X_ML_SP = 32  # muscle lane: softplus of ML_XSE
X_ML_LG = 33  # muscle lane: logistic of ML_XSE
X_ML_SP1 = 34  # muscle lane: softplus of ML_X1
X_ML_LG1 = 35  # muscle lane: logistic of ML_X1
X_TL_L = 36  # type lane: L at the end point of the type's muscle (L0)
X_TL_OMEGA = 37  # type lane: copy of omega
X_TL_BETA = 38  # type lane: copy of beta
X_TL_RHO = 39  # type lane: copy of rho
X_TL_FL = 40  # type lane: FL at TL_L
X_TL_FLL = 41  # type lane: dFL/dL at TL_L
X_SAVE = 42  # copy of the saved columns at the start of the step (error control)
N_USTATE_ALL = 50

# fibre-type state and scratch (tstate[t, :])
Y_YIELD = 0  # yield Y of the type
Y_A = 1  # A_t = sum of PCSA x Af over the type's units
Y_TARGET = 2  # yield target of the step
Y_EHALF = 3  # exp(-dt / 2 TY) of the step
Y_ANEW = 4  # A_t at the end of the step
Y_ESAG = 5  # ROS2: exp(-dt / TS) of the step
Y_GA = 6  # ROS2 cache: dFCE/dA_t = FL FV + FPE2 (F0)
Y_FL = 7  # ROS2 cache: FL at the current state
Y_FLL = 8  # ROS2 cache: dFL/dL
Y_DT = 9  # the dt that EHALF / ESAG belong to
Y_ASUB = 10  # ROS2: A_t at the end of the current mechanics sub-step
N_TSTATE_SAVED = 11  # columns 0..N_TSTATE_SAVED-1: the state a refined step restores
Y_SAVE = 11  # copy of the saved columns at the start of the step (error control)
N_TSTATE = 22
# --- end of generated layout

_INDEX = columns()
#: (upar column, tpar column) pairs of the unit copies of type coefficients (pack.py fills them).
UNIT_TYPE_COLUMNS = tuple(
    (_INDEX[ucol], _INDEX[src]) for ucol, src in sources("upar").items() if src.startswith("T_")
)

MODE_NATURAL, MODE_NO_LEFF, MODE_CONTINUOUS, MODE_FES, MODE_DIRECT = 0, 1, 2, 3, 4
MODE_CODES = {"natural": 0, "natural_no_leff": 1, "natural_continuous": 2, "fes": 3}

#: Per-muscle scheme codes. Codes >= SCHEME_ROS2 are the Rosenbrock family stepped by _ros2_step, codes
#: below it the Newton-iterated ones stepped by _step_muscle_implicit (step_batch / run_batch test that).
SCHEME_SDIRK2, SCHEME_ROS2, SCHEME_ROS2_RESOLVED = 1, 2, 3
#: Scheme "auto" (error-controlled, see :func:`_advance_ros2_family`) on a "ros2" / "ros2_resolved" base.
SCHEME_AUTO_ROS2, SCHEME_AUTO_RESOLVED = 4, 5


def _block(text: str) -> tuple[int, int]:
    """(start, end) offsets of the generated block's body in ``text``."""
    start = text.index("\n" + BEGIN + "\n") + len(BEGIN) + 2
    return start, text.index("\n" + END + "\n", start) + 1


def rewrite(path: Path = Path(__file__)) -> bool:
    """Rewrite the generated block of this file from TABLE; True if it changed."""
    text = path.read_text(encoding="utf-8")
    start, end = _block(text)
    new = text[:start] + generated_source() + text[end:]
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


def generated_block(path: Path = Path(__file__)) -> str:
    """The generated block as it stands in this file (a test compares it with :func:`generated_source`)."""
    text = path.read_text(encoding="utf-8")
    start, end = _block(text)
    return text[start:end]


if __name__ == "__main__":
    print("rewritten" if rewrite() else "up to date", file=sys.stderr)
