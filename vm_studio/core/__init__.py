"""VM Studio numerical core: Virtual Muscle equations, musculotendon block, batch, fibre protocol.

Self-contained (numpy, optionally numba; relative imports only) so that the exporter can copy this
folder verbatim into generated packages. Spec sections 1, 4.2-4.5, 5, 6.
"""

from ._jit import HAVE_NUMBA
from .batch import DEFAULT_DT_S, BatchResult, MuscleBatch
from .block import MuscleBlock, SimulationResult
from .fiber import FIBER_COLUMNS, simulate_fiber
from .initial import closed_form_length_l0, equilibrium_length_l0
from .parameters import (
    GLOBAL_KEYS,
    INITIAL_LENGTH_METHODS,
    RECRUITMENT_MODES,
    TYPE_ARRAY_KEYS,
    UNIT_ARRAY_KEYS,
    BlockParameters,
    FiberParameters,
)
from .ranges import (
    DT_RANGE_S,
    FASCICLE_LENGTH_MIN_L0,
    MIN_STEP_S,
    STIMULUS_MAX_PPS,
    InputClippedWarning,
    SimulationError,
)
from .recruitment import RecruitedUnit, recruitment_plan

__all__ = [
    "DEFAULT_DT_S",
    "DT_RANGE_S",
    "FASCICLE_LENGTH_MIN_L0",
    "FIBER_COLUMNS",
    "GLOBAL_KEYS",
    "HAVE_NUMBA",
    "INITIAL_LENGTH_METHODS",
    "MIN_STEP_S",
    "RECRUITMENT_MODES",
    "STIMULUS_MAX_PPS",
    "TYPE_ARRAY_KEYS",
    "UNIT_ARRAY_KEYS",
    "BatchResult",
    "BlockParameters",
    "FiberParameters",
    "InputClippedWarning",
    "MuscleBatch",
    "MuscleBlock",
    "RecruitedUnit",
    "SimulationError",
    "SimulationResult",
    "closed_form_length_l0",
    "equilibrium_length_l0",
    "recruitment_plan",
    "simulate_fiber",
]
