"""Batch entry points: one step (step_batch) and whole traces (run_batch) of a mixed-scheme batch; state
allocation.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._jit import (
    jit,
    unowned,
)
from .auto import (
    _advance_ros2_family,
)
from .constants import (
    AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0,
)
from .layout import (
    M_CT,
    M_L0,
    M_L0T,
    N_MSTATE,
    N_TSTATE,
    N_UPAR,
    N_USTATE,
    N_USTATE_ALL,
    S_FORCE_F0,
    S_L,
    S_V,
    SCHEME_AUTO_RESOLVED,
    SCHEME_AUTO_ROS2,
    SCHEME_ROS2,
)
from .ros2 import (
    jump_inputs,
)
from .sdirk2 import (
    _step_muscle_implicit,
)


@jit
def _check_shapes(
    upar: NDArray[np.float64],
    ustate: NDArray[np.float64],
    mstate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Refuse state arrays with too few columns (numba does not bounds-check: the scratch and save
    columns of a short array would overwrite the next row's state)."""
    if upar.shape[1] < N_UPAR or ustate.shape[1] < N_USTATE_ALL:
        raise ValueError("kernel: upar needs N_UPAR columns and ustate N_USTATE_ALL (see empty_state)")
    if mstate.shape[1] < N_MSTATE or tstate.shape[1] < N_TSTATE:
        raise ValueError("kernel: mstate needs N_MSTATE columns and tstate N_TSTATE (see empty_state)")
    if upar.shape[0] != ustate.shape[0]:
        raise ValueError("kernel: upar and ustate need one row per motor unit")
    if ustate.shape[0] < mstate.shape[0] or ustate.shape[0] < tstate.shape[0]:
        raise ValueError("kernel: ustate needs unit_rows rows, at least one per muscle and per fibre type")


@jit
def step_batch(
    dt: float,
    u1: NDArray[np.float64],
    p1_m: NDArray[np.float64],
    s1_pps: NDArray[np.float64],
    schemes: NDArray[np.int64],
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    upar: NDArray[np.float64],
    utype: NDArray[np.int64],
    tstart: NDArray[np.int64],
    ustart: NDArray[np.int64],
    mstate: NDArray[np.float64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
) -> None:
    """Advance every muscle of the batch by dt (inputs are per-muscle arrays at the end of the step);
    muscle m with the scheme code schemes[m]."""
    _check_shapes(upar, ustate, mstate, tstate)
    # the arrays the step takes, as views without reference counting (the caller holds the arrays)
    schemes = unowned(schemes)
    mpar, tpar, upar, utype = unowned(mpar), unowned(tpar), unowned(upar), unowned(utype)
    tstart, ustart = unowned(tstart), unowned(ustart)
    mstate, ustate, tstate = unowned(mstate), unowned(ustate), unowned(tstate)
    n_m = mpar.shape[0]
    any_ros2 = False
    for m in range(n_m):
        any_ros2 = any_ros2 or schemes[m] >= SCHEME_ROS2
    if any_ros2:
        _advance_ros2_family(
            0, dt, u1.reshape((1, n_m)), p1_m.reshape((1, n_m)), s1_pps.reshape((1, n_m)), schemes,
            np.zeros((3, n_m)), mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
        )  # fmt: skip
    for m in range(n_m):
        if schemes[m] < SCHEME_ROS2:
            _step_muscle_implicit(
                m, dt, u1[m], p1_m[m], s1_pps[m], mpar, tpar, upar, utype, tstart, ustart, mstate,
                ustate, tstate,
            )  # fmt: skip


@jit
def run_batch(
    times_s: NDArray[np.float64],
    activation: NDArray[np.float64],
    path_m: NDArray[np.float64],
    stimulus_pps: NDArray[np.float64],
    schemes: NDArray[np.int64],
    mpar: NDArray[np.float64],
    tpar: NDArray[np.float64],
    upar: NDArray[np.float64],
    utype: NDArray[np.int64],
    tstart: NDArray[np.int64],
    ustart: NDArray[np.int64],
    mstate: NDArray[np.float64],
    ustate: NDArray[np.float64],
    tstate: NDArray[np.float64],
    out_force_f0: NDArray[np.float64],
    out_length_l0: NDArray[np.float64],
    out_velocity: NDArray[np.float64],
    record_units: bool,
    out_units: NDArray[np.float64],
    jumps: NDArray[np.bool_],
) -> None:
    """Step through whole input arrays (rows = sample times, columns = muscles), muscle m with the
    scheme code schemes[m]. Row 0 of the outputs must already hold the initial state; row n holds the
    state after the step to times_s[n]. Where jumps[n] is set, the inputs jump to row n's at
    times_s[n - 1] (:func:`jump_inputs`) before that step, so the step holds them; elsewhere the inputs
    are linear from row n - 1 to row n over the step."""
    _check_shapes(upar, ustate, mstate, tstate)
    # the arrays the steps take, as views without reference counting (the caller holds the arrays)
    activation = unowned(activation)
    path_m = unowned(path_m)
    stimulus_pps = unowned(stimulus_pps)
    schemes = unowned(schemes)
    mpar, tpar, upar, utype = unowned(mpar), unowned(tpar), unowned(upar), unowned(utype)
    tstart, ustart = unowned(tstart), unowned(ustart)
    mstate, ustate, tstate = unowned(mstate), unowned(ustate), unowned(tstate)
    n_m = mpar.shape[0]
    any_ros2 = False
    for m in range(n_m):
        any_ros2 = any_ros2 or schemes[m] >= SCHEME_ROS2
    sub_in = np.zeros((3, n_m))
    for n in range(1, times_s.shape[0]):
        dt = times_s[n] - times_s[n - 1]
        if jumps[n]:
            jump_inputs(
                activation[n], path_m[n], stimulus_pps[n], mpar, tpar, upar, utype, tstart, ustart,
                mstate, ustate, tstate,
            )  # fmt: skip
        if any_ros2:
            _advance_ros2_family(
                n, dt, activation, path_m, stimulus_pps, schemes, sub_in,
                mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
            )  # fmt: skip
        for m in range(n_m):
            if schemes[m] < SCHEME_ROS2:
                _step_muscle_implicit(
                    m, dt, activation[n, m], path_m[n, m], stimulus_pps[n, m],
                    mpar, tpar, upar, utype, tstart, ustart, mstate, ustate, tstate,
                )  # fmt: skip
        for m in range(n_m):
            out_force_f0[n, m] = mstate[m, S_FORCE_F0]
            out_length_l0[n, m] = mstate[m, S_L]
            out_velocity[n, m] = mstate[m, S_V]
        if record_units:
            for ku in range(ustate.shape[0]):
                for j in range(N_USTATE):
                    out_units[n, ku, j] = ustate[ku, j]


def auto_scheme_codes(mpar: NDArray[np.float64]) -> NDArray[np.int64]:
    """Per-muscle scheme codes of scheme "auto" (see AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0)."""
    stiffness = mpar[:, M_CT] * mpar[:, M_L0] / mpar[:, M_L0T]
    return np.where(
        stiffness <= AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0, SCHEME_AUTO_ROS2, SCHEME_AUTO_RESOLVED
    ).astype(np.int64)


#: Rows of the unit arrays (upar, ustate) at least: a one-row Fortran-ordered array is also C-contiguous,
#: numba types it as a C array and would compile the kernel a second time for one-unit batches. The
#: padding rows belong to no muscle (outside every ustart range) and the unit loops never read them.
MIN_UNIT_ROWS = 2


def unit_rows(n_units: int, n_types: int) -> int:
    """Rows of the unit arrays of a batch of ``n_units`` motor units and ``n_types`` fibre-type rows: at
    least MIN_UNIT_ROWS, and at least n_types, since the mechanics lanes of ustate (X_ML_*, X_TL_*) are
    indexed by muscle and by type (every muscle has a unit, so n_units >= the number of muscles; a type
    may have none)."""
    return max(n_units, n_types, MIN_UNIT_ROWS)


def empty_state(
    n_muscles: int, n_types: int, n_units: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Zeroed state arrays (mstate, ustate, tstate) of the right shapes and orders (ustate: state
    columns 0..N_USTATE-1 then scratch, Fortran-ordered, :func:`unit_rows` rows)."""
    return (
        np.zeros((n_muscles, N_MSTATE)),
        np.zeros((unit_rows(n_units, n_types), N_USTATE_ALL), order="F"),
        np.zeros((n_types, N_TSTATE)),
    )
