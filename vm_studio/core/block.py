"""One musculotendon block (spec 5): the single-muscle face of :class:`~vm_studio.core.batch.MuscleBatch`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .batch import DEFAULT_DT_S, MuscleBatch
from .parameters import BlockParameters

__all__ = ["MuscleBlock", "SimulationResult"]


@dataclass
class SimulationResult:
    """Traces of one muscle, one row per time (row 0 = initial state, decisions item 9).

    SI ports plus the extra outputs of spec 5.1: ``force_n`` (tendon force, N), ``force_f0``,
    ``fascicle_length_l0``, ``fascicle_velocity_l0_per_s``; with internals, per-unit 2-D arrays
    [time, unit] in recruitment order: ``f_env, f_int, f_eff`` (f0.5), ``af``, ``sag``, ``yield_``,
    ``l_eff`` (L0).
    """

    time_s: NDArray[np.float64]
    activation: NDArray[np.float64]
    path_length_m: NDArray[np.float64]
    force_n: NDArray[np.float64]
    force_f0: NDArray[np.float64]
    fascicle_length_l0: NDArray[np.float64]
    fascicle_velocity_l0_per_s: NDArray[np.float64]
    stimulus_pps: NDArray[np.float64] | None = None
    f_env: NDArray[np.float64] | None = None
    f_int: NDArray[np.float64] | None = None
    f_eff: NDArray[np.float64] | None = None
    af: NDArray[np.float64] | None = None
    sag: NDArray[np.float64] | None = None
    yield_: NDArray[np.float64] | None = None
    l_eff: NDArray[np.float64] | None = None

    #: Names and order of the CSV columns of ``vm-studio simulate``.
    CSV_COLUMNS = (
        "time_s",
        "activation",
        "path_length_m",
        "force_N",
        "force_F0",
        "fascicle_length_L0",
        "fascicle_velocity_L0_per_s",
    )

    def table(self) -> NDArray[np.float64]:
        """The CSV_COLUMNS as a 2-D array [time, column]."""
        return np.column_stack(
            [
                self.time_s,
                self.activation,
                self.path_length_m,
                self.force_n,
                self.force_f0,
                self.fascicle_length_l0,
                self.fascicle_velocity_l0_per_s,
            ]
        )


class MuscleBlock:
    """Musculotendon block of one muscle (spec 5) with the fixed-step integrator (decisions item 8).

    Parameters
    ----------
    params : BlockParameters
    dt : float
        Default / maximal step in s (1 ms).
    scheme : {"auto", "ros2", "ros2_resolved", "sdirk2"}
        Integration scheme (see :class:`~vm_studio.core.batch.MuscleBatch`); "auto" (default) is error
        controlled on a "ros2" base ("ros2_resolved" when the tendon is very stiff relative to the
        fascicle); :attr:`muscle_scheme` tells which.

    Notes
    -----
    Defined input ranges (:mod:`vm_studio.core.ranges`): every output is finite, or the call raises
    :class:`~vm_studio.core.ranges.SimulationError` (a ``ValueError``) naming the time and the input.

    - ``dt`` in DT_RANGE_S = 1e-6..1e-2 s (else ``ValueError``); one :meth:`step` may be as short as
      MIN_STEP_S = 1e-12 s.
    - Activation outside [0, 1] is saturated to [0, 1], an FES stimulus to 0..STIMULUS_MAX_PPS; both are
      counted (:attr:`activation_clipped_count`, :attr:`stimulus_clipped_count`, since the last reset)
      and the first one warns (:class:`~vm_studio.core.ranges.InputClippedWarning`).
    - Path lengths outside :attr:`path_length_range_m` (and non-finite inputs) are refused. Inside it, a
      path shorter than the slack tendon gives a slack tendon (~0 force) and a fascicle at or above
      FASCICLE_LENGTH_MIN_L0 = 0.5 L0, the fascicle's hard stop.

    Examples
    --------
    >>> block = MuscleBlock(params)                      # doctest: +SKIP
    >>> block.reset(path_length_m=0.30)                  # doctest: +SKIP
    >>> force_n = block.step(1e-3, 0.5, 0.30)            # one 1-kHz coupling tick
    """

    def __init__(self, params: BlockParameters, dt: float = DEFAULT_DT_S, scheme: str = "auto") -> None:
        if not isinstance(params, BlockParameters):
            raise TypeError(f"MuscleBlock needs BlockParameters, got {type(params).__name__}")
        self.params = params
        self._batch = MuscleBatch([params], dt=dt, scheme=scheme)
        self._f0_n = float(self._batch.f0_n[0])

    @property
    def dt(self) -> float:
        return self._batch.dt

    @property
    def path_length_range_m(self) -> tuple[float, float]:
        """(lowest, highest) path length in m this block accepts (BlockParameters.path_length_range_m)."""
        low, high = self._batch.path_length_range_m[0]
        return float(low), float(high)

    @property
    def activation_clipped_count(self) -> int:
        """Activation inputs outside [0, 1] saturated since the last reset (a simulate counts its samples)."""
        return int(self._batch.activation_clipped_count[0])

    @property
    def stimulus_clipped_count(self) -> int:
        """FES stimulus inputs outside 0..STIMULUS_MAX_PPS pulses/s saturated since the last reset."""
        return int(self._batch.stimulus_clipped_count[0])

    @property
    def muscle_scheme(self) -> str:
        """The scheme of this muscle: "auto(ros2)", "auto(ros2_resolved)", "ros2", "ros2_resolved" or
        "sdirk2"."""
        return self._batch.muscle_schemes[0]

    def reset(
        self, path_length_m: float, activation: float = 0.0, stimulus_pps: float = 0.0, time_s: float = 0.0
    ) -> None:
        """Initial state at the given path length (m) at ``time_s`` (s, the block's clock); see
        :meth:`MuscleBatch.reset`."""
        self._batch.reset(path_length_m, activation, stimulus_pps, time_s)

    def step(
        self,
        dt: float | None,
        activation: float,
        path_length_m: float,
        stimulus_pps: float = 0.0,
        hold: bool = False,
    ) -> float:
        """Advance by ``dt`` s (None = the block's dt; MIN_STEP_S to 1e-2 s) to the end-of-step inputs,
        linear from the last step's inputs; with ``hold`` the inputs are the values from the current
        time on, held over the step (FMI 2.0 co-simulation; :meth:`MuscleBatch.step`). Returns the
        tendon force in N (finite; see the class notes for the input ranges)."""
        # = float(self._batch.force_n[0]), the same product, without the per-tick array
        return self._batch._advance(dt, activation, path_length_m, stimulus_pps, hold) * self._f0_n

    @property
    def time_s(self) -> float:
        return self._batch.time_s

    @property
    def force_n(self) -> float:
        return float(self._batch.force_n[0])

    @property
    def force_f0(self) -> float:
        return float(self._batch.force_f0[0])

    @property
    def fascicle_length_l0(self) -> float:
        return float(self._batch.fascicle_length_l0[0])

    @property
    def fascicle_velocity_l0_per_s(self) -> float:
        return float(self._batch.fascicle_velocity_l0_per_s[0])

    @property
    def activation(self) -> float:
        """The last activation input, saturated to [0, 1] (pass-through output, spec 5.1)."""
        return float(self._batch.activation[0])

    def unit_internals(self) -> dict[str, NDArray[np.float64]]:
        """Current per-unit internals (f_int, f_eff, l_eff, sag, af, f_env, yield_), recruitment order."""
        return self._batch.unit_internals()

    def simulate(
        self,
        times_s: ArrayLike,
        activation: ArrayLike,
        path_length_m: ArrayLike,
        stimulus_pps: ArrayLike | None = None,
        internals: bool = False,
        resume: bool = False,
        interpolation: str = "linear",
    ) -> SimulationResult:
        """Whole traces from the initial state (``resume``: from the current state, see
        :meth:`MuscleBatch.simulate`); inputs are numbers or arrays over ``times_s``, linear between
        samples or held (``interpolation="hold"``, the FMI 2.0 convention). Every trace is finite; the
        ``activation`` (and ``stimulus_pps``) of the result are the saturated inputs the block used."""
        r = self._batch.simulate(
            times_s, activation, path_length_m, stimulus_pps, internals, resume, interpolation
        )
        extra: dict[str, NDArray[np.float64]] = {}
        if internals:
            extra = {name: values for name, values in r.units.items()}  # type: ignore[union-attr]  # set with internals
        return SimulationResult(
            time_s=r.time_s,
            activation=r.activation[:, 0],
            path_length_m=r.path_length_m[:, 0],
            force_n=r.force_n[:, 0],
            force_f0=r.force_f0[:, 0],
            fascicle_length_l0=r.fascicle_length_l0[:, 0],
            fascicle_velocity_l0_per_s=r.fascicle_velocity_l0_per_s[:, 0],
            stimulus_pps=r.stimulus_pps[:, 0] if stimulus_pps is not None else None,
            **extra,
        )
