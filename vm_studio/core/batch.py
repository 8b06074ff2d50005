"""Many musculotendon blocks stepped together in one kernel call (spec 5).

A batch can mix muscles of any size, unit count and recruitment mode; results are bit-for-bit those
of the same muscles run one at a time (each muscle's arithmetic is independent and identical).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import NoReturn, SupportsFloat, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import kernel as kern
from .elements import frequency_envelope, fse
from .initial import initial_length_l0
from .pack import Packed
from .parameters import BlockParameters
from .ranges import (
    DT_RANGE_S,
    FASCICLE_LENGTH_MIN_L0,
    MIN_STEP_S,
    PATH_MAX_PASSIVE_FORCE_F0,
    PATH_MIN_FRACTION_OF_LPATH,
    STIMULUS_MAX_PPS,
    InputClippedWarning,
    SimulationError,
)

__all__ = ["DEFAULT_DT_S", "INTERPOLATIONS", "BatchResult", "MuscleBatch"]

#: Default fixed step, 1 ms (decisions item 8).
DEFAULT_DT_S = 1e-3
#: Scheme names; "auto" (the default) picks "ros2" or "ros2_resolved" per muscle (kernel.auto_scheme_codes).
_SCHEMES = {
    "auto": None,
    "ros2": kern.SCHEME_ROS2,
    "ros2_resolved": kern.SCHEME_ROS2_RESOLVED,
    "sdirk2": kern.SCHEME_SDIRK2,
}
#: How inputs between samples are taken by :meth:`MuscleBatch.simulate`: "linear" (default) between
#: samples; "hold" = zero-order hold, sample k held over [t_k, t_k+1) (the FMI 2.0 co-simulation
#: convention: the inputs set before doStep(t, h) are the values at t, held over the step).
INTERPOLATIONS = ("linear", "hold")
UNIT_FIELDS = ("f_int", "f_eff", "l_eff", "sag", "af", "f_env", "yield_")
_UNIT_COLUMNS = (kern.X_FINT, kern.X_FEFF, kern.X_LEFF, kern.X_SAG, kern.X_AF, kern.X_FENV, kern.X_YIELD)


def _as_float(name: str, value: SupportsFloat | str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(out):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return out


def _block_dt(value: float) -> float:
    """The block's step ``dt`` in s, checked against :data:`~vm_studio.core.ranges.DT_RANGE_S`."""
    dt = _as_float("dt", value)
    low, high = DT_RANGE_S
    if not low <= dt <= high:
        raise ValueError(f"dt must be in {low:g}..{high:g} s (the block's step range), got {value!r}")
    return dt


def _step_dt(value: float) -> float:
    """One step's length in s: :data:`~vm_studio.core.ranges.MIN_STEP_S` to the top of DT_RANGE_S."""
    dt = _as_float("dt", value)
    if not MIN_STEP_S <= dt <= DT_RANGE_S[1]:
        raise ValueError(
            f"dt of a step must be in {MIN_STEP_S:g}..{DT_RANGE_S[1]:g} s (MIN_STEP_S to DT_RANGE_S), "
            f"got {value!r}"
        )
    return dt


@dataclass
class BatchResult:
    """Traces of a batch run: 2-D arrays [time, muscle] (``time_s`` is 1-D); with internals,
    ``units[field]`` is [time, unit over all muscles] for each of UNIT_FIELDS."""

    time_s: NDArray[np.float64]
    activation: NDArray[np.float64]
    path_length_m: NDArray[np.float64]
    stimulus_pps: NDArray[np.float64]
    force_n: NDArray[np.float64]
    force_f0: NDArray[np.float64]
    fascicle_length_l0: NDArray[np.float64]
    fascicle_velocity_l0_per_s: NDArray[np.float64]
    units: dict[str, NDArray[np.float64]] | None = None


class _StateArray:
    """A state array of :class:`MuscleBatch` (mstate, ustate, tstate) in the batch's own storage, which is
    in the kernel's layout (:func:`kernel.empty_state`).

    Reading gives the storage (ustate: a view of its first ``n_units`` rows, see kernel.MIN_UNIT_ROWS);
    assigning copies the values into it (another shape is refused). The kernel therefore always gets its
    arrays in one layout: a second layout would cost a second numba specialisation (~25 s).
    """

    def __init__(self, rows_attr: str | None = None) -> None:
        self.rows_attr = rows_attr
        self.name = ""
        self.attr = ""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.attr = "_" + name + "_storage"

    @overload
    def __get__(self, obj: None, owner: type | None = None) -> _StateArray: ...
    @overload
    def __get__(self, obj: object, owner: type | None = None) -> NDArray[np.float64]: ...
    def __get__(self, obj: object | None, owner: type | None = None) -> _StateArray | NDArray[np.float64]:
        if obj is None:
            return self
        storage: NDArray[np.float64] = getattr(obj, self.attr)
        return storage if self.rows_attr is None else storage[: getattr(obj, self.rows_attr)]

    def __set__(self, obj: object, value: ArrayLike) -> None:
        current = self.__get__(obj)
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape != current.shape:
            raise ValueError(f"{self.name} must have shape {current.shape}, got {arr.shape}")
        current[...] = arr


class MuscleBatch:
    """A batch of musculotendon blocks (spec 5) with a fixed-step integrator (decisions item 8).

    Parameters
    ----------
    params_list : list of BlockParameters
        One entry per muscle (any mix of sizes, unit counts and recruitment modes).
    dt : float, optional
        Maximal step in s used by :meth:`simulate` (default 1 ms) and the default of :meth:`step`.
    scheme : {"auto", "ros2", "ros2_resolved", "sdirk2"}
        Integration scheme (see :mod:`vm_studio.core.kernel`). "auto" (default, the accurate one): error
        controlled; each muscle's step is one "ros2" step ("ros2_resolved" when its tendon is very stiff
        relative to its fascicle, c_T L0/L0T above kernel.AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0),
        redone in 2, 4, ... 64 equal sub-steps inside the step where its error indicator asks for it
        (slack-tendon flights, impacts, path kinks, fast transients); outputs stay on the step grid.
        Fixed-step schemes, fast but not accurate under slack-tendon transients: "ros2" = exponential
        motor-unit update + linearly implicit Rosenbrock mechanics; "ros2_resolved" = the same with
        gamma = 1 - 1/sqrt 2 and the mechanics always resolved by sub-steps; "sdirk2" = RK4 motor units +
        Newton-iterated SDIRK2 mechanics (~9x slower than "ros2"). :attr:`muscle_schemes` tells which.

    Notes
    -----
    Ports are SI (decisions item 7): activation 0..1, path length in m, force in N, time in s, FES
    stimulus in pulses/s. :meth:`step` takes the inputs at the *end* of the step, linear from the
    previous tick inside the step; with ``hold=True`` it takes the inputs from the current time on, held
    over the step (the FMI 2.0 co-simulation convention; :meth:`simulate` with ``interpolation="hold"``).

    Input ranges (:mod:`vm_studio.core.ranges`); every output is finite or the call raises
    :class:`~vm_studio.core.ranges.SimulationError` naming the time and the input:

    - ``dt`` in DT_RANGE_S (1e-6..1e-2 s); a single :meth:`step` from MIN_STEP_S (1e-12 s) to 1e-2 s;
    - activation outside [0, 1] and stimulus outside 0..STIMULUS_MAX_PPS (1000 pps) are saturated and
      counted per muscle (:attr:`activation_clipped_count`, :attr:`stimulus_clipped_count`, since the
      last reset), with one
      :class:`~vm_studio.core.ranges.InputClippedWarning` per batch;
    - path lengths outside each muscle's :attr:`path_length_range_m` and non-finite inputs are refused.
    """

    #: State arrays (kernel.empty_state); see :class:`_StateArray`.
    mstate = _StateArray()
    ustate = _StateArray("n_units")
    tstate = _StateArray()

    def __init__(
        self, params_list: Iterable[BlockParameters], dt: float = DEFAULT_DT_S, scheme: str = "auto"
    ) -> None:
        self.packed = Packed(list(params_list))
        self.dt = _block_dt(dt)
        if scheme not in _SCHEMES:
            raise ValueError(f"scheme must be one of {tuple(_SCHEMES)}, got {scheme!r}")
        self.scheme = scheme
        p = self.packed
        if scheme == "auto":
            self._scheme_codes = kern.auto_scheme_codes(p.mpar)
        else:
            self._scheme_codes = np.full(p.n_muscles, _SCHEMES[scheme], dtype=np.int64)
        names = {code: name for name, code in _SCHEMES.items() if code is not None}
        names.update({kern.SCHEME_AUTO_ROS2: "auto(ros2)", kern.SCHEME_AUTO_RESOLVED: "auto(ros2_resolved)"})
        #: The scheme each muscle is integrated with, batch order: a name of _SCHEMES other than "auto",
        #: or "auto(ros2)" / "auto(ros2_resolved)" (error-controlled, on that base scheme).
        self.muscle_schemes = tuple(names[int(code)] for code in self._scheme_codes)
        self._mstate_storage, self._ustate_storage, self._tstate_storage = kern.empty_state(
            p.n_muscles, p.n_types, p.n_units
        )
        self.f0_n = p.mpar[:, kern.M_F0].copy()
        # step()'s input buffers: activation, path (m), stimulus (pps); rows of one C-contiguous array
        self._step_inputs = tuple(np.zeros((3, p.n_muscles)))
        limits = np.array([bp.path_length_range_m for bp in p.params], dtype=np.float64).reshape(-1, 2)
        self._path_low = np.ascontiguousarray(limits[:, 0])
        self._path_high = np.ascontiguousarray(limits[:, 1])
        # the one-muscle limits as floats: the per-tick check of step() compares plain numbers
        self._path_low_1 = float(limits[0, 0])
        self._path_high_1 = float(limits[0, 1])
        self._activation_clipped = np.zeros(p.n_muscles, dtype=np.int64)
        self._stimulus_clipped = np.zeros(p.n_muscles, dtype=np.int64)
        self._warned_clipping = False
        self.time_s = 0.0
        self._ready = False

    # ------------------------------------------------------------------ helpers
    @property
    def params(self) -> list[BlockParameters]:
        """The muscles' parameters, in batch order."""
        return self.packed.params

    @property
    def n_muscles(self) -> int:
        return self.packed.n_muscles

    @property
    def n_units(self) -> int:
        """Motor units of the batch (the rows of :attr:`ustate`)."""
        return self.packed.n_units

    @property
    def path_length_range_m(self) -> NDArray[np.float64]:
        """[muscle, (lowest, highest)] path lengths in m each muscle accepts
        (:attr:`BlockParameters.path_length_range_m`)."""
        return np.column_stack((self._path_low, self._path_high))

    @property
    def activation_clipped_count(self) -> NDArray[np.int64]:
        """Per muscle: activation samples outside [0, 1] saturated since the last reset (reset,
        :meth:`step` and :meth:`simulate` inputs; a simulate counts its samples, not its sub-steps)."""
        return self._activation_clipped.copy()

    @property
    def stimulus_clipped_count(self) -> NDArray[np.int64]:
        """Per muscle: FES stimulus samples outside 0..STIMULUS_MAX_PPS pulses/s saturated since the last
        reset."""
        return self._stimulus_clipped.copy()

    def _per_muscle(
        self, name: str, value: ArrayLike, out: NDArray[np.float64] | None = None, time_s: float = 0.0
    ) -> NDArray[np.float64]:
        """``value`` (a number or one value per muscle) as a float64 array per muscle, checked finite; written
        into ``out`` if given (the preallocated input buffers of :meth:`step`). ``time_s`` is the time the
        value belongs to (for the error message)."""
        if isinstance(value, float | int) and not isinstance(value, bool):
            # a plain number (np.float64 included): the per-tick path of step(), ~0.5 us instead of ~11 us
            number = float(value)
            if not math.isfinite(number):
                raise SimulationError(f"{name} = {number!r} at t = {time_s:.9g} s is not a finite number")
            if out is None:
                return np.full(self.n_muscles, number)
            if out.shape[0] == 1:
                out[0] = number
            else:
                out.fill(number)
            return out
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 0:
            arr = np.full(self.n_muscles, float(arr))
        if arr.shape != (self.n_muscles,):
            raise ValueError(
                f"{name} must be a number or have one value per muscle ({self.n_muscles}), "
                f"got shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise SimulationError(f"{name} = {arr.tolist()} at t = {time_s:.9g} s is not finite")
        if out is not None:
            out[:] = arr
            return out
        return np.array(arr, dtype=np.float64)  # a copy: saturation works in place

    # ------------------------------------------------------------------ input ranges
    def _admit(
        self, act: NDArray[np.float64], path: NDArray[np.float64], stim: NDArray[np.float64], t: float
    ) -> None:
        """Saturate and count the activations outside [0, 1] and stimuli outside 0..STIMULUS_MAX_PPS in
        place, and refuse path lengths outside the muscles' ranges (per-muscle inputs at ``t`` s)."""
        if self.n_muscles == 1:  # plain-number compares: the per-tick path of MuscleBlock.step
            if not self._path_low_1 <= path[0] <= self._path_high_1:
                self._path_error(path[None, :], [t])
            if act[0] < 0.0 or act[0] > 1.0:
                self._activation_clipped += self._saturate(act[None, :], "activation", 1.0, [t])
            if stim[0] < 0.0 or stim[0] > STIMULUS_MAX_PPS:
                self._stimulus_clipped += self._saturate(stim[None, :], "stimulus_pps", STIMULUS_MAX_PPS, [t])
            return
        if not (np.all(path >= self._path_low) and np.all(path <= self._path_high)):
            self._path_error(path[None, :], [t])
        if np.any(act < 0.0) or np.any(act > 1.0):
            self._activation_clipped += self._saturate(act[None, :], "activation", 1.0, [t])
        if np.any(stim < 0.0) or np.any(stim > STIMULUS_MAX_PPS):
            self._stimulus_clipped += self._saturate(stim[None, :], "stimulus_pps", STIMULUS_MAX_PPS, [t])

    def _saturate(
        self,
        values: NDArray[np.float64],
        name: str,
        high: float,
        times: Sequence[float] | NDArray[np.float64],
    ) -> NDArray[np.int64]:
        """Clip ``values`` [time, muscle] to [0, high] in place and warn the first time a block clips
        (InputClippedWarning); returns the number of clipped samples per muscle."""
        outside = (values < 0.0) | (values > high)
        if not self._warned_clipping:
            self._warned_clipping = True
            row, m = np.argwhere(outside)[0]
            rule = "saturated to [0, 1]" if name == "activation" else f"saturated to 0..{high:g} pulses/s"
            counter = "activation_clipped_count" if name == "activation" else "stimulus_clipped_count"
            warnings.warn(
                InputClippedWarning(
                    f"{name} = {float(values[row, m])!r} at t = {float(times[row]):.9g} s (muscle "
                    f"{self.packed.params[m].name!r}) is outside its range and was {rule}; every such "
                    f"input is counted ({counter}), this warning is given once per block"
                ),
                stacklevel=5,
            )
        np.clip(values, 0.0, high, out=values)
        return np.count_nonzero(outside, axis=0)  # type: ignore[no-any-return]  # typed Any with an axis

    def _path_error(self, path: NDArray[np.float64], times: Sequence[float] | NDArray[np.float64]) -> None:
        """Raise SimulationError for the first path sample [time, muscle] outside its muscle's range."""
        bad = ~((path >= self._path_low) & (path <= self._path_high))  # NaN too
        row, m = np.argwhere(bad)[0]
        value = float(path[row, m])
        low, high = float(self._path_low[m]), float(self._path_high[m])
        params = self.packed.params[m]
        why = (
            "a path length must be a positive, finite number of metres; "
            if not (math.isfinite(value) and value > 0.0)
            else ""
        )
        raise SimulationError(
            f"path_length_m = {value!r} m at t = {times[row]:.9g} s is outside the path length range "
            f"{low:.6g}..{high:.6g} m of muscle {params.name!r} ({why}path_length_range_m: from "
            f"max({FASCICLE_LENGTH_MIN_L0:g} L0, {PATH_MIN_FRACTION_OF_LPATH:g} x path Lmax "
            f"{params.path_lmax_m:.6g} m) to the path the passive muscle stretches to at "
            f"{PATH_MAX_PASSIVE_FORCE_F0:g} F0)"
        )

    def _non_finite(
        self,
        time_s: float,
        act: NDArray[np.float64],
        path: NDArray[np.float64],
        stim: NDArray[np.float64],
        m: int,
    ) -> NoReturn:
        """Raise SimulationError for a non-finite state of muscle m reached at ``time_s`` (a step to the
        inputs act, path, stim); the batch must be reset before it steps again."""
        self._ready = False
        params = self.packed.params[m]
        extra = f", stimulus {float(stim[m])!r} pps" if params.recruitment_mode == "fes" else ""
        raise SimulationError(
            f"muscle {params.name!r} reached a non-finite state at t = {time_s:.9g} s (activation "
            f"{float(act[m])!r}, path {float(path[m])!r} m{extra}); the block must be reset"
        )

    # ------------------------------------------------------------------ state
    def reset(
        self,
        path_length_m: ArrayLike,
        activation: ArrayLike = 0.0,
        stimulus_pps: ArrayLike = 0.0,
        time_s: float = 0.0,
    ) -> None:
        """Initial state (decisions item 9, spec 5.2, 5.6): CE length from the passive equilibrium (or
        the closed form) at the initial path, v = 0, f_int = f_eff = 0, L_eff = 1, S = aS1, Y = 1,
        U_eff = 0; ``activation``/``stimulus_pps`` are the t = 0 inputs the first step starts from."""
        start = _as_float("time_s", time_s)
        path = self._per_muscle("path_length_m", path_length_m, time_s=start)
        act = self._per_muscle("activation", activation, time_s=start)
        stim = self._per_muscle("stimulus_pps", stimulus_pps, time_s=start)
        self._activation_clipped[:] = 0
        self._stimulus_clipped[:] = 0
        self._admit(act, path, stim, start)
        p = self.packed
        self.mstate[:] = 0.0
        self.ustate[:] = 0.0
        self.tstate[:] = 0.0
        for m, bp in enumerate(p.params):
            length = initial_length_l0(
                bp.initial_length_method, path[m], bp.l0_m, bp.l0t_m, bp.fascicle_lmax_l0, bp.globals
            )
            self.mstate[m, kern.S_L] = length
            self.mstate[m, kern.S_UPREV] = act[m]
            self.mstate[m, kern.S_PPREV] = path[m]
            self.mstate[m, kern.S_STIMPREV] = stim[m]
            g = bp.globals
            self.mstate[m, kern.S_FORCE_F0] = fse(
                (path[m] - length * bp.l0_m) / bp.l0t_m, g["ct"], g["kt"], g["lrt"]
            )
            self.mstate[m, kern.S_FCE_F0] = self.mstate[m, kern.S_FORCE_F0]
            lo, hi = p.ustart[m], p.ustart[m + 1]
            self.ustate[lo:hi, kern.X_LEFF] = 1.0 if bp.recruitment_mode in ("natural", "fes") else length
            for ku in range(lo, hi):
                ti = p.utype[ku]
                self.ustate[ku, kern.X_SAG] = p.tpar[ti, kern.T_AS1] if p.tpar[ti, kern.T_SAG_ON] else 1.0
                self.ustate[ku, kern.X_FENV] = self._f_env_now(ku, act[m], stim[m], bp.recruitment_mode)
        self.ustate[:, kern.X_YIELD] = 1.0
        self.tstate[:, kern.Y_YIELD] = 1.0
        kern.prime_batch(
            p.mpar, p.tpar, p.upar, p.utype, p.tstart, p.ustart,
            self._mstate_storage, self._ustate_storage, self._tstate_storage,
        )  # fmt: skip
        self.time_s = start
        self._ready = True

    def _f_env_now(self, ku: int, u: float, stim: float, mode: str) -> float:
        p = self.packed
        ti = p.utype[ku]
        threshold = p.upar[ku, kern.U_THRESHOLD]
        if mode == "fes":
            return stim / p.tpar[ti, kern.T_FHALF] if u >= threshold else 0.0
        return frequency_envelope(u, threshold, p.tpar[ti, kern.T_FMIN], p.tpar[ti, kern.T_FMAX])

    def step(
        self,
        dt: float | None,
        activation: ArrayLike,
        path_length_m: ArrayLike,
        stimulus_pps: ArrayLike = 0.0,
        hold: bool = False,
    ) -> NDArray[np.float64]:
        """Advance all muscles by ``dt`` s to the given end-of-step inputs; returns the tendon forces in N.

        ``activation`` (0..1), ``path_length_m`` (m) and ``stimulus_pps`` (FES only) are numbers or one
        value per muscle. Call :meth:`reset` first. ``dt`` (None = the batch's dt) from MIN_STEP_S to the
        top of DT_RANGE_S. Without ``hold`` the inputs are linear over the step from the last step's
        inputs; with ``hold`` they are the inputs from the current time on, held over the step (they
        jump here if they differ from the last ones: ``kernel.jump_inputs``). Raises SimulationError
        for a path outside a muscle's range or a non-finite state (the batch must then be reset).
        """
        self._advance(dt, activation, path_length_m, stimulus_pps, hold)
        return self.force_n

    def _advance(
        self,
        dt: float | None,
        activation: ArrayLike,
        path_length_m: ArrayLike,
        stimulus_pps: ArrayLike,
        hold: bool = False,
    ) -> float:
        """:meth:`step` without building the returned array; returns the tendon force (F0) of muscle 0."""
        if not self._ready:
            raise RuntimeError(
                "call reset(path_length_m) before step(): the initial CE length comes from "
                "the initial path length"
            )
        dt = self.dt if dt is None else _step_dt(dt)
        p = self.packed
        buf = self._step_inputs
        t_end = self.time_s + dt
        if (
            self.n_muscles == 1
            and type(activation) is float
            and type(path_length_m) is float
            and type(stimulus_pps) is float
            and 0.0 <= activation <= 1.0
            and 0.0 <= stimulus_pps <= STIMULUS_MAX_PPS
            and self._path_low_1 <= path_length_m <= self._path_high_1
        ):
            # the per-tick case of MuscleBlock.step: one muscle, plain numbers inside their ranges
            act, path, stim = buf
            act[0] = activation
            path[0] = path_length_m
            stim[0] = stimulus_pps
        else:
            t_in = self.time_s if hold else t_end  # the time the inputs are the values of
            act = self._per_muscle("activation", activation, buf[0], t_in)
            path = self._per_muscle("path_length_m", path_length_m, buf[1], t_in)
            stim = self._per_muscle("stimulus_pps", stimulus_pps, buf[2], t_in)
            self._admit(act, path, stim, t_in)
        if hold:
            kern.jump_inputs(
                act, path, stim, p.mpar, p.tpar, p.upar, p.utype, p.tstart, p.ustart,
                self._mstate_storage, self._ustate_storage, self._tstate_storage,
            )  # fmt: skip
        kern.step_batch(
            dt,
            act,
            path,
            stim,
            self._scheme_codes,
            p.mpar,
            p.tpar,
            p.upar,
            p.utype,
            p.tstart,
            p.ustart,
            self._mstate_storage,
            self._ustate_storage,
            self._tstate_storage,
        )
        self.time_s = t_end
        # every output finite (a NaN or an infinity makes the difference NaN); one muscle: plain numbers
        mstate = self._mstate_storage  # (not the descriptor: this runs once per co-simulation tick)
        force = float(mstate[0, kern.S_FORCE_F0])
        if self.n_muscles == 1:
            if force - force != 0.0:
                self._non_finite(t_end, act, path, stim, 0)
        else:
            forces = mstate[:, kern.S_FORCE_F0]
            if not math.isfinite(float(np.sum(forces))):
                self._non_finite(t_end, act, path, stim, int(np.flatnonzero(~np.isfinite(forces))[0]))
        return force

    # ------------------------------------------------------------------ outputs
    @property
    def force_f0(self) -> NDArray[np.float64]:
        """Tendon force in F0 per muscle."""
        return self.mstate[:, kern.S_FORCE_F0].copy()

    @property
    def force_n(self) -> NDArray[np.float64]:
        """Tendon force in N per muscle (block output 1, spec 5.1)."""
        return self.mstate[:, kern.S_FORCE_F0] * self.f0_n

    @property
    def fascicle_length_l0(self) -> NDArray[np.float64]:
        return self.mstate[:, kern.S_L].copy()

    @property
    def fascicle_velocity_l0_per_s(self) -> NDArray[np.float64]:
        return self.mstate[:, kern.S_V].copy()

    @property
    def activation(self) -> NDArray[np.float64]:
        """The last activation input, saturated to [0, 1] (pass-through output, spec 5.1)."""
        return self.mstate[:, kern.S_UPREV].copy()

    def unit_internals(self) -> dict[str, NDArray[np.float64]]:
        """Current per-unit internals {field: array over all units} for UNIT_FIELDS."""
        return {
            name: self.ustate[:, col].copy() for name, col in zip(UNIT_FIELDS, _UNIT_COLUMNS, strict=True)
        }

    # ------------------------------------------------------------------ whole traces
    def _input_matrix(self, name: str, value: ArrayLike, times: NDArray[np.float64]) -> NDArray[np.float64]:
        n_t = times.shape[0]
        arr = np.asarray(value, dtype=np.float64)
        if arr.ndim == 0:
            arr = np.full((n_t, self.n_muscles), float(arr))
        elif arr.ndim == 1:
            if arr.shape[0] != n_t:
                raise ValueError(f"{name} must have one value per time ({n_t}), got {arr.shape[0]}")
            arr = np.repeat(arr[:, None], self.n_muscles, axis=1)
        if arr.shape != (n_t, self.n_muscles):
            raise ValueError(
                f"{name} must have shape (n_times, n_muscles) = ({n_t}, {self.n_muscles}), got {arr.shape}"
            )
        finite = np.isfinite(arr)
        if not np.all(finite) and name != "path_length_m":  # a path is refused by its range check
            row, m = np.argwhere(~finite)[0]
            raise SimulationError(f"{name} = {float(arr[row, m])!r} at t = {times[row]:.9g} s is not finite")
        return np.array(arr, dtype=np.float64, order="C")  # a copy: saturation works in place

    def simulate(
        self,
        times_s: ArrayLike,
        activation: ArrayLike,
        path_length_m: ArrayLike,
        stimulus_pps: ArrayLike | None = None,
        internals: bool = False,
        resume: bool = False,
        interpolation: str = "linear",
    ) -> BatchResult:
        """Run from the initial state over ``times_s`` (strictly increasing, s).

        With ``resume`` the run continues from the current state instead: ``times_s[0]`` must be the
        current time and row 0 of the inputs the inputs of the last step (the last row of the previous
        call; it is not counted again). A long run cut into such pieces gives the bits of one call, so
        callers can stream results of any duration in bounded memory.

        Inputs are numbers, 1-D arrays over time (same for all muscles) or [time, muscle] arrays. With
        ``interpolation="linear"`` (default) they are linear between samples; with ``"hold"`` sample k
        is held over [t_k, t_k+1) (zero-order hold: the FMI 2.0 co-simulation convention, so an FMU fed
        the same samples by a standard master gives this trace) and the last sample only counts for the
        checks. Intervals longer than ``dt`` are split into equal sub-steps of at most ``dt`` (inputs
        linear inside the interval, or held). Row 0 is the initial state (decisions item 9); row n is the
        state after stepping to ``times_s[n]``, with the tendon force at the path reached there (with
        "hold": the path of sample n - 1, the left limit before the jump to sample n).

        Activation samples outside [0, 1] and stimulus samples outside 0..STIMULUS_MAX_PPS are saturated
        (the result's ``activation`` / ``stimulus_pps`` hold the values used) and counted. Raises
        SimulationError, naming the time and the value, for a path sample outside a muscle's
        :attr:`path_length_range_m`, a non-finite input, an interval shorter than MIN_STEP_S, or a
        non-finite state (which the kernel never reaches inside the ranges: the check is the guarantee
        that no NaN or infinity is returned).
        """
        if interpolation not in INTERPOLATIONS:
            raise ValueError(
                f"interpolation must be one of {', '.join(INTERPOLATIONS)}, got {interpolation!r}"
            )
        hold = interpolation == "hold"
        times = _checked_times(times_s)
        act = self._input_matrix("activation", activation, times)
        path = self._input_matrix("path_length_m", path_length_m, times)
        stim = self._input_matrix("stimulus_pps", 0.0 if stimulus_pps is None else stimulus_pps, times)
        if not (np.all(path >= self._path_low) and np.all(path <= self._path_high)):
            self._path_error(path, times)
        n_act: int | NDArray[np.int64]
        n_stim: int | NDArray[np.int64]
        n_act = n_stim = 0
        if np.any(act < 0.0) or np.any(act > 1.0):
            first = (act[0] < 0.0) | (act[0] > 1.0)
            n_act = self._saturate(act, "activation", 1.0, times) - (first if resume else 0)
        if np.any(stim < 0.0) or np.any(stim > STIMULUS_MAX_PPS):
            first = (stim[0] < 0.0) | (stim[0] > STIMULUS_MAX_PPS)
            n_stim = self._saturate(stim, "stimulus_pps", STIMULUS_MAX_PPS, times) - (first if resume else 0)
        if resume:
            if not self._ready:
                raise RuntimeError("simulate(resume=True) continues a run: call reset() or simulate() first")
            if abs(float(times[0]) - self.time_s) > 1e-9 * max(1.0, abs(self.time_s)):
                raise ValueError(
                    f"simulate(resume=True): times_s[0] = {float(times[0])!r} s must be the current time "
                    f"{self.time_s!r} s"
                )
        fine_t, (fine_act, fine_path, fine_stim), pick, jumps = _step_grid(
            times, (act, path, stim), self.dt, hold
        )
        if not resume:
            self.reset(path[0], act[0], stim[0], time_s=times[0])  # zeroes the counts
        self._activation_clipped += n_act
        self._stimulus_clipped += n_stim
        n_f = fine_t.shape[0]
        p = self.packed
        out_force = np.zeros((n_f, self.n_muscles))
        out_l = np.zeros((n_f, self.n_muscles))
        out_v = np.zeros((n_f, self.n_muscles))
        out_force[0] = self.mstate[:, kern.S_FORCE_F0]
        out_l[0] = self.mstate[:, kern.S_L]
        out_v[0] = self.mstate[:, kern.S_V]
        # the kernel records every row of its unit arrays (padding included: kernel.MIN_UNIT_ROWS)
        out_units = np.zeros((n_f if internals else 1, p.upar.shape[0], kern.N_USTATE))
        out_units[0] = self._ustate_storage[:, : kern.N_USTATE]
        kern.run_batch(
            fine_t,
            np.ascontiguousarray(fine_act),
            np.ascontiguousarray(fine_path),
            np.ascontiguousarray(fine_stim),
            self._scheme_codes,
            p.mpar,
            p.tpar,
            p.upar,
            p.utype,
            p.tstart,
            p.ustart,
            self._mstate_storage,
            self._ustate_storage,
            self._tstate_storage,
            out_force,
            out_l,
            out_v,
            bool(internals),
            out_units,
            jumps,
        )
        self.time_s = float(times[-1])
        finite = np.isfinite(out_force) & np.isfinite(out_l) & np.isfinite(out_v)
        if not np.all(finite):
            row, m = np.argwhere(~finite)[0]
            self._non_finite(float(fine_t[row]), fine_act[row], fine_path[row], fine_stim[row], int(m))
        if pick is not None:
            out_force, out_l, out_v = out_force[pick], out_l[pick], out_v[pick]
            if internals:
                out_units = out_units[pick]
        units: dict[str, NDArray[np.float64]] | None = None
        if internals:
            units = {
                name: out_units[:, : p.n_units, col].copy()
                for name, col in zip(UNIT_FIELDS, _UNIT_COLUMNS, strict=True)
            }
        return BatchResult(
            time_s=times.copy(),
            activation=act,
            path_length_m=path,
            stimulus_pps=stim,
            force_n=out_force * self.f0_n,
            force_f0=out_force,
            fascicle_length_l0=out_l,
            fascicle_velocity_l0_per_s=out_v,
            units=units,
        )


def _checked_times(times_s: ArrayLike) -> NDArray[np.float64]:
    """``times_s`` as a contiguous float array: non-empty, finite, strictly increasing, and no interval
    shorter than MIN_STEP_S (``ValueError`` / ``SimulationError`` otherwise)."""
    times = np.ascontiguousarray(np.asarray(times_s, dtype=np.float64).reshape(-1))
    if times.shape[0] < 1 or not np.all(np.isfinite(times)):
        raise ValueError("times_s must be a non-empty array of finite times in s")
    intervals = np.diff(times)
    if np.any(intervals <= 0.0):
        raise ValueError("times_s must be strictly increasing")
    if np.any(intervals < MIN_STEP_S):
        k = int(np.flatnonzero(intervals < MIN_STEP_S)[0])
        raise SimulationError(
            f"times_s: the interval {intervals[k]!r} s from t = {times[k]:.9g} s is shorter than the "
            f"shortest step, MIN_STEP_S = {MIN_STEP_S:g} s"
        )
    return times


def _step_grid(
    times: NDArray[np.float64], inputs: tuple[NDArray[np.float64], ...], dt: float, hold: bool
) -> tuple[NDArray[np.float64], tuple[NDArray[np.float64], ...], NDArray[np.int64] | None, NDArray[np.bool_]]:
    """The kernel's step grid of a simulate call: (fine times, the [time, muscle] inputs at them, the rows
    of the sample times in it or None when it is the sample grid, the per-row jump flags).

    An interval longer than ``dt`` is split into ceil(interval / dt) equal sub-steps (a relative slack of
    1e-9 keeps grids like round(arange(0, T, dt), 12) at one step per interval), the sample times kept
    exactly. Linear inputs are interpolated at the sub-step ends. Held inputs: every step of interval k
    takes sample k, and its first step jumps to it (``kernel.jump_inputs``)."""
    n_t = times.shape[0]
    n_sub = np.maximum(1, np.ceil(np.diff(times) / dt * (1.0 - 1e-9)).astype(np.int64))
    if np.all(n_sub == 1):
        if hold:  # the step to row n holds sample n - 1, jumped to at t_n-1
            inputs = tuple(np.concatenate((x[:1], x[:-1])) for x in inputs)
        return times, inputs, None, np.full(n_t, hold, dtype=np.bool_)
    interval = np.repeat(np.arange(n_t - 1), n_sub)
    first = np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
    frac = (np.arange(interval.shape[0]) - first + 1) / n_sub[interval]
    fine_t = np.concatenate((times[:1], times[interval] + frac * (times[interval + 1] - times[interval])))
    pick = np.concatenate(([0], np.cumsum(n_sub)))
    fine_t[pick] = times  # output times exactly
    jumps = np.zeros(fine_t.shape[0], dtype=np.bool_)
    if hold:
        row = np.concatenate(([0], interval))  # the sample each fine step holds
        jumps[pick[:-1] + 1] = True  # the first sub-step of each interval
        return fine_t, tuple(x[row] for x in inputs), pick, jumps
    n_m = inputs[0].shape[1]
    fine = tuple(np.column_stack([np.interp(fine_t, times, x[:, m]) for m in range(n_m)]) for x in inputs)
    return fine_t, fine, pick, jumps
