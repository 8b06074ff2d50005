"""Defined input ranges of the musculotendon block, and what the core does outside them (spec 0, 1.1, 3.2, 5).

Guarantee: every output of :class:`~vm_studio.core.batch.MuscleBatch` and
:class:`~vm_studio.core.block.MuscleBlock` is a finite number, or the call stops with
:class:`SimulationError` (a ``ValueError``) naming the input, its value and the time.

Inputs (SI ports, decisions item 7):

- **activation** (spec 5.1, nominally 0..1): a value outside [0, 1] is saturated to [0, 1] and counted
  (``activation_clipped_count``); the first one of a block raises an :class:`InputClippedWarning`. An FES
  **stimulus** outside 0..:data:`STIMULUS_MAX_PPS` pulses/s is saturated the same way
  (``stimulus_clipped_count``).
- **path length** (m): the muscle's :func:`path_length_range_m`; outside it (and for any non-finite
  value) the step or run is refused with :class:`SimulationError`.
- **step**: the block's ``dt`` (its maximal step) must lie in :data:`DT_RANGE_S`; a single ``step(dt)``
  may be as short as :data:`MIN_STEP_S` (a host's partial last step) and no longer than the top of
  :data:`DT_RANGE_S`.

Inside the path range the model can still drive the fascicle towards zero length: with the tendon
slack (a path shorter than the slack tendon) the passive fascicle force FPE1 > 0 has no counterpart,
and below ~0.54-0.60 L0 (FL + FPE2 = 0 for the shipped fibre types, spec 1.1 items 3-4) the CE force
is clipped at 0 (spec 1.2), so nothing stops a fascicle that shortens past it. The block therefore
bounds the fascicle length below by :data:`FASCICLE_LENGTH_MIN_L0`: the initial state is floored there
(:func:`vm_studio.core.initial.initial_length_l0`) and the kernel treats it as a hard stop. The
physiological reading: sarcomeres cannot shorten much below half their optimal length (thick filaments
of 1.6 um pressed against the Z discs at ~1.3 um of an optimal 2.4-2.7 um, spec 2.1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = [
    "DT_RANGE_S",
    "FASCICLE_LENGTH_MIN_L0",
    "FIBER_TEST_FREQUENCY_F05",
    "FIBER_TEST_LENGTH_L0",
    "FIBER_TEST_LMAX_L0",
    "MIN_STEP_S",
    "PATH_MAX_PASSIVE_FORCE_F0",
    "PATH_MIN_FRACTION_OF_LPATH",
    "STIMULUS_MAX_PPS",
    "InputClippedWarning",
    "SimulationError",
    "passive_path_m",
    "path_length_range_m",
    "path_lmax_m",
]

#: Defined input ranges of the isolated-fibre protocol (kernel.run_fiber, ``vm-studio fiber-test``, the
#: editors' protocol plots): fascicle length (L0), frequency (f0.5) and the Lmax (L0) that normalises
#: FPE1. Outside them the fascicle equations are not meant to be used (FL and FPE2 below 0.3 L0, FPE1
#: above 2.5 L0 reach tens of F0) and a typing error is the likely cause.
FIBER_TEST_LENGTH_L0 = (0.3, 2.5)
FIBER_TEST_FREQUENCY_F05 = (0.0, 100.0)
FIBER_TEST_LMAX_L0 = (0.5, 5.0)

#: Shortest fascicle length (L0): the hard stop of the fascicle (module docstring). A step that would
#: end below it ends at it with the velocity max(V, 0) (an inelastic stop), and the passive initial
#: state is floored at it. Below every state of the normal regime: the stored hard cases (slack tendons,
#: impacts, full-activation shortening) reach 0.60 L0 at the least, and an active fascicle stops
#: shortening at 0.54-0.60 L0 (its force vanishes there).
FASCICLE_LENGTH_MIN_L0 = 0.5

#: Lower end of the path range as a fraction of the muscle's path Lmax (spec 3.2: the path at the
#: anatomical limit). Joint ranges move a musculotendon path over roughly 0.6-1.0 of its path Lmax, so
#: this is half the shortest anatomical path; there the slack tendon of a long-tendon muscle (feline
#: plantaris: L0T 10 cm, path Lmax 12 cm) is folded to 27 % of its length. Half the path Lmax is
#: accepted for every muscle, and so is 0.95 L0T + 0.5 L0 (the shortest path of the editor's force
#: plots) for every fascicle Lmax up to 1.67 L0.
PATH_MIN_FRACTION_OF_LPATH = 0.3

#: Upper end of the path range: the path at which the PASSIVE musculotendon (fascicle on FPE1 at V = 0
#: in series with the tendon on FSE) carries this force, in F0. Ten times the muscle's maximal isometric
#: force lies beyond any force the tissue bears (tendons rupture at a few F0) and far beyond the range
#: FSE and FPE1 were fitted over (~1-2 F0); 1.2 x path Lmax carries at most 4.1 F0 passively for every
#: shipped muscle. With activation, a steady force at that path stays below it plus the largest active
#: force (about 1.8 F0 when lengthening); a path that jumps across the range within one step stretches
#: the tendon before the fascicle can follow (hundreds of F0 for a very short tendon), finite all the same.
PATH_MAX_PASSIVE_FORCE_F0 = 10.0

#: Accepted range (s) of the block's step ``dt`` (the maximal internal step of MuscleBatch and
#: MuscleBlock, ``vm-studio simulate --dt``, the FMU's ``dt_s``). Below 1 us a smaller step resolves
#: nothing more (the fastest mechanical modes of the model are ~1e-5 s, spec 5.7) and only multiplies the
#: work (already a million steps per simulated second at the limit); above 10 ms the rise/fall stages
#: (Tf ~ 10-100 ms) and the sub-stepped mechanics are no longer resolved.
DT_RANGE_S = (1e-6, 1e-2)

#: Highest FES stimulus frequency (pulses/s); above it the stimulus is saturated. Motor units fuse at
#: 2-4 f0.5 (below ~150 pps for every fibre type, spec 1.4), so nothing changes beyond it, and it keeps
#: the rise/fall and Af arithmetic of the units finite (plain Python raises on an overflowing exp).
STIMULUS_MAX_PPS = 1000.0

#: Shortest single step (s) accepted by ``step(dt)`` (e.g. a host's last partial step; the kernel stays
#: finite down to here: the input slopes divide by dt).
MIN_STEP_S = 1e-12


class SimulationError(ValueError):
    """An input outside its documented range, or a non-finite state, at a time of a run.

    The message names the time (s), the input and its value (and for a non-finite state the inputs of
    that step). A ``ValueError``, so that callers that report bad input report it too.
    """


class InputClippedWarning(UserWarning):
    """An activation outside [0, 1] or an FES stimulus outside 0..STIMULUS_MAX_PPS was saturated (see the
    module docstring). Raised once per block; every saturation is counted."""


def _softplus(x: float) -> float:
    if x > 0.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


def _softplus_inverse(y: float) -> float:
    """x with softplus(x) = ln(1 + e^x) = y, for y > 0."""
    if y > 30.0:
        return y + math.log(-math.expm1(-y))
    return math.log(math.expm1(y))


def passive_path_m(
    force_f0: float, l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]
) -> float:
    """Path length (m) at which the passive musculotendon carries ``force_f0`` (> 0, F0): the fascicle on
    FPE1(L, V = 0) = force, L = Lmax (Lr1 + k1 softplus^-1(force/(c1 k1))), in series with the tendon on
    FSE(LT) = force, LT = LrT + kT softplus^-1(force/(cT kT)) (spec 1.1 items 1-2); P = L L0 + LT L0T."""
    length_l0 = lmax_l0 * (g["lr1"] + g["k1"] * _softplus_inverse(force_f0 / (g["c1"] * g["k1"])))
    tendon_l0t = g["lrt"] + g["kt"] * _softplus_inverse(force_f0 / (g["ct"] * g["kt"]))
    return length_l0 * l0_m + tendon_l0t * l0t_m


def path_lmax_m(l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]) -> float:
    """The muscle's path Lmax (m), from the fascicle Lmax (spec 3.2): the path whose passive equilibrium
    puts the fascicle at Lmax, Lmax L0 + LT* L0T with FSE(LT*) = FPE1(Lmax, 0) = c1 k1 softplus((1 -
    Lr1)/k1)."""
    force = g["c1"] * g["k1"] * _softplus((1.0 - g["lr1"]) / g["k1"])
    tendon_l0t = g["lrt"] + g["kt"] * _softplus_inverse(force / (g["ct"] * g["kt"]))
    return lmax_l0 * l0_m + tendon_l0t * l0t_m


def path_length_range_m(
    l0_m: float, l0t_m: float, lmax_l0: float, g: Mapping[str, float]
) -> tuple[float, float]:
    """(lowest, highest) path length in m the block accepts for a muscle (see the module docstring).

    lowest = max(FASCICLE_LENGTH_MIN_L0 L0, PATH_MIN_FRACTION_OF_LPATH x path Lmax): never shorter than
    the shortest fascicle (the tendon would have a negative length), nor than 0.3 x the path at the
    anatomical limit. highest = :func:`passive_path_m` (PATH_MAX_PASSIVE_FORCE_F0). Below the slack
    tendon the tendon carries ~0 force and the fascicle stays at or above FASCICLE_LENGTH_MIN_L0.
    """
    shortest_fascicle = FASCICLE_LENGTH_MIN_L0 * l0_m
    low = max(shortest_fascicle, PATH_MIN_FRACTION_OF_LPATH * path_lmax_m(l0_m, l0t_m, lmax_l0, g))
    high = passive_path_m(PATH_MAX_PASSIVE_FORCE_F0, l0_m, l0t_m, lmax_l0, g)
    return low, high
