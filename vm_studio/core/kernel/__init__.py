"""The fixed-step integration kernel over flat arrays (spec 1, 4, 5; decisions item 8), as a package.

- :mod:`.layout`: the column layout of the flat arrays and the mode / scheme codes;
- :mod:`.constants`: the schemes' tuning constants;
- :mod:`.common`, :mod:`.mechanics`: scalar helpers and the mechanics of the half-mass;
- :mod:`.units_rk4` / :mod:`.units_exp`: the motor-unit states, RK4 ("sdirk2") or exact piecewise
  ("ros2" family);
- one module per scheme: :mod:`.sdirk2`, :mod:`.ros2` ("ros2", "ros2_resolved"), :mod:`.auto` (error
  control on the Rosenbrock family);
- :mod:`.driver`: the batch entry points (step_batch, run_batch, prime_batch via ros2, jump_inputs);
- :mod:`.fiber_protocol`: the isolated-fibre protocol.

What each scheme does, why, and the measured accuracy and speed: docs/numerics.md. All arrays are
float64 (int64 for indices) and modified in place. The code is compiled with numba when available,
otherwise it runs as plain Python (same source, same operation order, the same bits).

Every name of the modules is available here (``kernel.S_L``, ``kernel.step_batch``, ...).
"""

from __future__ import annotations

from .auto import REFINE_PENDING as REFINE_PENDING
from .auto import _advance_ros2_family as _advance_ros2_family
from .auto import _implausible as _implausible
from .auto import _is_auto as _is_auto
from .auto import _mark_refinements as _mark_refinements
from .auto import _refine_muscle as _refine_muscle
from .auto import _restore_muscle as _restore_muscle
from .auto import _save_batch as _save_batch
from .auto import _step_error as _step_error
from .common import _continuous_activations as _continuous_activations
from .common import _exp_neg as _exp_neg
from .common import _exp_neg_taylor as _exp_neg_taylor
from .common import _f_env as _f_env
from .common import _logistic as _logistic
from .common import _softplus as _softplus
from .common import _softplus_logistic as _softplus_logistic
from .common import _stop_fascicle as _stop_fascicle
from .common import _stopped as _stopped
from .common import _ueff_rk4 as _ueff_rk4
from .constants import _MAX_SUBSTEPS as _MAX_SUBSTEPS
from .constants import AUTO_MAX_SUBSTEPS as AUTO_MAX_SUBSTEPS
from .constants import AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0 as AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0
from .constants import AUTO_TOL_F0 as AUTO_TOL_F0
from .constants import AUTO_TOL_L0 as AUTO_TOL_L0
from .constants import AUTO_TOL_V as AUTO_TOL_V
from .constants import AUTO_TRIGGER as AUTO_TRIGGER
from .constants import CASCADE_TF_CHANGE as CASCADE_TF_CHANGE
from .constants import GAMMA as GAMMA
from .constants import GAMMA_ROS2 as GAMMA_ROS2
from .constants import GAMMA_ROS2_RESOLVED as GAMMA_ROS2_RESOLVED
from .constants import IMPLAUSIBLE_FACTOR as IMPLAUSIBLE_FACTOR
from .constants import IMPLAUSIBLE_G_F0 as IMPLAUSIBLE_G_F0
from .constants import MECH_MAX_SUBSTEPS as MECH_MAX_SUBSTEPS
from .constants import MECH_OMEGA_H as MECH_OMEGA_H
from .constants import MECH_ZETA_MAX as MECH_ZETA_MAX
from .constants import ROS2_OMEGA_H as ROS2_OMEGA_H
from .constants import ROS2_RESOLVED_OMEGA_H as ROS2_RESOLVED_OMEGA_H
from .constants import TAU_UEFF_FALL_S as TAU_UEFF_FALL_S
from .constants import TAU_UEFF_RISE_S as TAU_UEFF_RISE_S
from .driver import MIN_UNIT_ROWS as MIN_UNIT_ROWS
from .driver import _check_shapes as _check_shapes
from .driver import auto_scheme_codes as auto_scheme_codes
from .driver import empty_state as empty_state
from .driver import run_batch as run_batch
from .driver import step_batch as step_batch
from .driver import unit_rows as unit_rows
from .fiber_protocol import (
    run_fiber as run_fiber,
)
from .layout import M_C1 as M_C1
from .layout import M_C2 as M_C2
from .layout import M_CT as M_CT
from .layout import M_ETA as M_ETA
from .layout import M_F0 as M_F0
from .layout import M_K as M_K
from .layout import M_K1 as M_K1
from .layout import M_K2 as M_K2
from .layout import M_KT as M_KT
from .layout import M_L0 as M_L0
from .layout import M_L0T as M_L0T
from .layout import M_LMAX as M_LMAX
from .layout import M_LR1 as M_LR1
from .layout import M_LR2 as M_LR2
from .layout import M_LRT as M_LRT
from .layout import M_MASS as M_MASS
from .layout import M_MODE as M_MODE
from .layout import MODE_CODES as MODE_CODES
from .layout import MODE_CONTINUOUS as MODE_CONTINUOUS
from .layout import MODE_DIRECT as MODE_DIRECT
from .layout import MODE_FES as MODE_FES
from .layout import MODE_NATURAL as MODE_NATURAL
from .layout import MODE_NO_LEFF as MODE_NO_LEFF
from .layout import N_MPAR as N_MPAR
from .layout import N_MSTATE as N_MSTATE
from .layout import N_MSTATE_SAVED as N_MSTATE_SAVED
from .layout import N_TPAR as N_TPAR
from .layout import N_TSTATE as N_TSTATE
from .layout import N_TSTATE_SAVED as N_TSTATE_SAVED
from .layout import N_UPAR as N_UPAR
from .layout import N_USTATE as N_USTATE
from .layout import N_USTATE_ALL as N_USTATE_ALL
from .layout import S_ERR_L as S_ERR_L
from .layout import S_ERR_V as S_ERR_V
from .layout import S_FCE_F0 as S_FCE_F0
from .layout import S_FORCE_F0 as S_FORCE_F0
from .layout import S_FSE_LT as S_FSE_LT
from .layout import S_G as S_G
from .layout import S_GL as S_GL
from .layout import S_GP as S_GP
from .layout import S_GV as S_GV
from .layout import S_L as S_L
from .layout import S_NMECH as S_NMECH
from .layout import S_NSUB as S_NSUB
from .layout import S_P1 as S_P1
from .layout import S_P1L as S_P1L
from .layout import S_P1LL as S_P1LL
from .layout import S_PPREV as S_PPREV
from .layout import S_SAVE as S_SAVE
from .layout import S_STIMPREV as S_STIMPREV
from .layout import S_UEFF as S_UEFF
from .layout import S_UPREV as S_UPREV
from .layout import S_V as S_V
from .layout import SCHEME_AUTO_RESOLVED as SCHEME_AUTO_RESOLVED
from .layout import SCHEME_AUTO_ROS2 as SCHEME_AUTO_ROS2
from .layout import SCHEME_ROS2 as SCHEME_ROS2
from .layout import SCHEME_ROS2_RESOLVED as SCHEME_ROS2_RESOLVED
from .layout import SCHEME_SDIRK2 as SCHEME_SDIRK2
from .layout import T_AF as T_AF
from .layout import T_AS1 as T_AS1
from .layout import T_AS2 as T_AS2
from .layout import T_AV0 as T_AV0
from .layout import T_AV1 as T_AV1
from .layout import T_AV2 as T_AV2
from .layout import T_BETA as T_BETA
from .layout import T_BV as T_BV
from .layout import T_CV0 as T_CV0
from .layout import T_CV1 as T_CV1
from .layout import T_CY as T_CY
from .layout import T_FHALF as T_FHALF
from .layout import T_FMAX as T_FMAX
from .layout import T_FMIN as T_FMIN
from .layout import T_NF0 as T_NF0
from .layout import T_NF1 as T_NF1
from .layout import T_OMEGA as T_OMEGA
from .layout import T_RHO as T_RHO
from .layout import T_SAG_ON as T_SAG_ON
from .layout import T_TF1 as T_TF1
from .layout import T_TF2 as T_TF2
from .layout import T_TF3 as T_TF3
from .layout import T_TF4 as T_TF4
from .layout import T_TL as T_TL
from .layout import T_TS as T_TS
from .layout import T_TY as T_TY
from .layout import T_VMAX as T_VMAX
from .layout import T_VY as T_VY
from .layout import T_YIELD_ON as T_YIELD_ON
from .layout import U_AF as U_AF
from .layout import U_AS1 as U_AS1
from .layout import U_AS2 as U_AS2
from .layout import U_FMIN as U_FMIN
from .layout import U_FSLOPE as U_FSLOPE
from .layout import U_INV_FHALF as U_INV_FHALF
from .layout import U_NF0 as U_NF0
from .layout import U_NF1 as U_NF1
from .layout import U_PCSA as U_PCSA
from .layout import U_SAG_ON as U_SAG_ON
from .layout import U_TF1 as U_TF1
from .layout import U_TF2 as U_TF2
from .layout import U_TF3 as U_TF3
from .layout import U_TF4 as U_TF4
from .layout import U_THRESHOLD as U_THRESHOLD
from .layout import U_TL as U_TL
from .layout import U_TS as U_TS
from .layout import UNIT_TYPE_COLUMNS as UNIT_TYPE_COLUMNS
from .layout import X_AF as X_AF
from .layout import X_AFPREV as X_AFPREV
from .layout import X_FEFF as X_FEFF
from .layout import X_FENV as X_FENV
from .layout import X_FINT as X_FINT
from .layout import X_IN_ESAG as X_IN_ESAG
from .layout import X_IN_L as X_IN_L
from .layout import X_IN_MODE as X_IN_MODE
from .layout import X_IN_S0 as X_IN_S0
from .layout import X_IN_S1 as X_IN_S1
from .layout import X_IN_STEP as X_IN_STEP
from .layout import X_IN_U0 as X_IN_U0
from .layout import X_IN_U1 as X_IN_U1
from .layout import X_IN_V as X_IN_V
from .layout import X_IN_YEND as X_IN_YEND
from .layout import X_LEFF as X_LEFF
from .layout import X_SAG as X_SAG
from .layout import X_SAVE as X_SAVE
from .layout import X_SLOW as X_SLOW
from .layout import X_YIELD as X_YIELD
from .layout import Y_A as Y_A
from .layout import Y_ANEW as Y_ANEW
from .layout import Y_ASUB as Y_ASUB
from .layout import Y_DT as Y_DT
from .layout import Y_EHALF as Y_EHALF
from .layout import Y_ESAG as Y_ESAG
from .layout import Y_FL as Y_FL
from .layout import Y_FLL as Y_FLL
from .layout import Y_GA as Y_GA
from .layout import Y_SAVE as Y_SAVE
from .layout import Y_TARGET as Y_TARGET
from .layout import Y_YIELD as Y_YIELD
from .mechanics import _fl_pair as _fl_pair
from .mechanics import _fpe2_pair as _fpe2_pair
from .mechanics import _fv_branch as _fv_branch
from .mechanics import _fv_slopes as _fv_slopes
from .mechanics import _mech_substeps as _mech_substeps
from .mechanics import _mech_substeps_resolved as _mech_substeps_resolved
from .mechanics import _solve_stage as _solve_stage
from .mechanics import mechanics_residual as mechanics_residual
from .ros2 import _ros2_step as _ros2_step
from .ros2 import _yield_target as _yield_target
from .ros2 import jump_inputs as jump_inputs
from .ros2 import prime_batch as prime_batch
from .sdirk2 import _sdirk2_steps as _sdirk2_steps
from .sdirk2 import _step_muscle_implicit as _step_muscle_implicit
from .units_exp import _advance_leff as _advance_leff
from .units_exp import _advance_unit_exp as _advance_unit_exp
from .units_exp import _advance_unit_fast as _advance_unit_fast
from .units_exp import _advance_units_vectorised as _advance_units_vectorised
from .units_exp import _af_mid as _af_mid
from .units_exp import _af_value as _af_value
from .units_exp import _af_vectorised as _af_vectorised
from .units_exp import _cascade as _cascade
from .units_exp import _cascade_e as _cascade_e
from .units_exp import _cascade_piece as _cascade_piece
from .units_exp import _envelope_ends as _envelope_ends
from .units_exp import _f_on as _f_on
from .units_exp import _leff_inv_tau as _leff_inv_tau
from .units_exp import _tf_branch as _tf_branch
from .units_rk4 import _advance_unit as _advance_unit
from .units_rk4 import _substeps as _substeps
from .units_rk4 import _unit_rates as _unit_rates
