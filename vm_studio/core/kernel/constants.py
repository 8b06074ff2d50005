"""Tuning constants of the schemes (sub-step criteria, error-control tolerances); their measured effect is in
docs/numerics.md.
"""

from __future__ import annotations

import math

#: Scheme "auto" (the default of MuscleBatch/MuscleBlock): "ros2" for every muscle whose tendon, at high
#: force, is at most this stiff in F0 per L0 of fascicle length (c_T L0 / L0T; 28 to 100 for every shipped
#: muscle but one), "ros2_resolved" for stiffer ones. With a very stiff tendon (pectoralis_major_clavicular,
#: L0T 0.3 cm for L0 14.4 cm: 1336 F0/L0) the force follows the fascicle at ~1000x its own scale and
#: ROS2's large error constant (gamma = 1 + 1/sqrt 2) on the tendon-mass mode costs 2.9 % F0 at 1 ms
#: (test_accuracy_all_muscles); "ros2_resolved" 0.028 %, "sdirk2" 0.082 % at 3x the cost.
AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0 = 300.0
#: Scheme "ros2_resolved": ROS2 with gamma = 1 - 1/sqrt 2 (L-stable too, a much smaller error constant) and
#: the mechanics ALWAYS resolved, rho(J) h <= ROS2_RESOLVED_OMEGA_H whatever the damping (the small
#: gamma tolerates only a ~17 % underestimate of the stiffness by the lagged Jacobian, so it is never
#: used on unresolved steps: with the "ros2" sub-step rule it diverged on feline muscles).
GAMMA_ROS2_RESOLVED = 1.0 - math.sqrt(0.5)
ROS2_RESOLVED_OMEGA_H = 0.1
GAMMA = 1.0 - math.sqrt(0.5)
#: ROS2 (Verwer et al. 1999) parameter, L-stable choice.
GAMMA_ROS2 = 1.0 + math.sqrt(0.5)
#: Natural-continuous U_eff filter time constants in s (spec 6): rising, falling.
TAU_UEFF_RISE_S, TAU_UEFF_FALL_S = 0.03, 0.15
_MAX_SUBSTEPS = 4096
#: Motor units of the "ros2" family (units_exp): the rise/fall cascade's pieces.
#: The rise branch's Tf = TF1 L^2 + TF2 f_env follows f_env, which an activation step or an FES train onset
#: ramps by up to ~2 f0.5 inside one step: with Tf frozen at the step's midpoint that put f_int 10 % off
#: (campaign m0130, feline F at a 64.6 pps onset: Tf 12.1 -> 27.3 ms over the step), an error the slow
#: filters kept for tens of ms. A piece over which the rise Tf changes by more than CASCADE_TF_CHANGE
#: of its smaller end is split into equal sub-pieces below it (at most CASCADE_MAX_PIECES); the error
#: of the frozen midpoint falls with the square of the change.
CASCADE_TF_CHANGE = 0.1
CASCADE_MAX_PIECES = 32
#: Newton iterations of :func:`units_exp._crossing` (from the linear guess; a fixed count keeps the bits
#: of plain Python and numba equal).
CROSSING_NEWTON_ITERATIONS = 4
#: SDIRK2 mechanics sub-stepping (see :func:`_mech_substeps`): target omega h, damping-ratio limit, cap.
#: 0.2 brings pectoralis_major_clavicular within 0.1 % F0 at 1 ms (0.082 %; 0.172 % with 0.5).
MECH_OMEGA_H = 0.2
#: The same criterion for the "ros2" mechanics sub-steps: omega h <= 0.25 (ROS2 has the larger error
#: constant on the lightly damped oscillation; 0.5 left deltoid_posterior at 0.10 % F0, 0.25 gives 0.06 %).
ROS2_OMEGA_H = 0.25
MECH_ZETA_MAX = 1.0
MECH_MAX_SUBSTEPS = 64
#: Scheme "auto": local tolerances of a 1 ms step (force in F0, fascicle length in L0, velocity in L0/s),
#: the indicator above which a step is refined (in units of these tolerances) and the most sub-steps a
#: step is split into (:func:`_refine_muscle`).
AUTO_TOL_F0 = 5e-5
AUTO_TOL_L0 = 2e-5
AUTO_TOL_V = 5e-4
#: The velocity tolerance of a taut muscle that "auto" runs with "ros2_resolved" (a tendon stiffer than
#: AUTO_ROS2_MAX_TENDON_STIFFNESS_F0_PER_L0): a passive fascicle ringing against such a tendon, lightly
#: damped for ~40 cycles after a release, carried the velocity errors of the accepted steps (estimates of
#: 3-6 tolerances) into a phase error and a late impact 0.109 % F0 off, at 1, 0.5 and 0.25 ms alike
#: (campaign m0140, m0170: 0.056 % and 0.041 % with this). Halving the trigger instead refined 29 % of
#: pectoralis_major_clavicular's steps on the arm benchmark (its units' miss) and halved that batch's speed.
AUTO_TOL_V_RESOLVED = 2.5e-4
AUTO_TRIGGER = 6.0
#: "auto": the weight (F0/L0) of the motor units' length miss |L_new - L_n - V_n dt| in the force error,
#: used instead of the tendon stiffness where that is larger. The miss reaches the force through Af's nf
#: and L_eff (slopes of at most ~5 F0/L0 for the shipped fibre types), and it also marks steps whose
#: velocity changed strongly, which the embedded estimate underrates (campaign m0017 bursts, 433 F0/L0
#: tendon: 0.081 % F0 with a weight of 10, 0.041 % with 50). Weighed by the tendon stiffness instead, a
#: stiff tendon's 1 kHz ringing refined 75 % of pectoralis_major_clavicular's steps (1.4 % with 50;
#: docs/numerics.md, "What the error control weighs").
AUTO_UNIT_LENGTH_GAIN_F0_PER_L0 = 50.0
AUTO_MAX_SUBSTEPS = 64
#: The velocity tolerance while the tendon is slack (force below AUTO_SLACK_F0 at either end of the step):
#: a free flight turns a velocity error into a length error and a shifted tendon impact (the stored
#: passive-stretch case, impact 0.24 s after the release: 0.11 L0/s off at 1 ms with AUTO_TOL_V, 0.02 with
#: 3e-5). Light muscles decelerate sharply at the impact (campaign m0037, 44 g, F0 471 N: 1.5 L0/s to 0
#: in 2 ms), where the velocity one sample after it is ~400x the flight's velocity error: 0.073 L0/s
#: with 3e-5, 0.025 with 1e-5. A fascicle flying off its tendon onto a stiff one (campaign m0140, 500 F0/L0)
#: picked up 4.8e-5 and 2.1e-5 L0/s in two accepted steps (estimates 4.4 and 1.8 tolerances) and met the
#: tendon 0.11 s later 0.109 % F0 off; 0.056 % with 5e-6.
AUTO_TOL_V_SLACK = 5e-6
#: The tendon counts as slack below AUTO_SLACK_F0 (F0), or below AUTO_UNLOADING_F0 while the fascicle moves
#: faster than AUTO_UNLOADING_MIN_V (L0/s) at either end of the step: a fast fascicle crosses the tendon's
#: toe in a few steps on its way to a flight, where ~1e-3 F0 still acts. With the 1e-3 F0 bound alone
#: those steps kept AUTO_TOL_V and missed V by 5e-4 L0/s each, which the flight after them carried into
#: the impact (campaign m0210 at 1.4 L0/s: 0.47 % F0 at 1 ms; 0.021 % with the unloading band). The
#: velocity bound keeps muscles that merely pass near slack out of the band: the benchmark batch's muscles
#: pass 1.6e-3 F0 at 0.25 L0/s (10 units each; at 1.07 L0/s with 4 units, whose steps a bound of 0.5 L0/s
#: refined 1.5x over for nothing), while the campaign's releases fly off at 1.1-1.9 L0/s; refining the
#: benchmark muscles there cost ~10 % of its speed.
AUTO_SLACK_F0 = 1e-3
AUTO_UNLOADING_F0 = 5e-3
AUTO_UNLOADING_MIN_V = 1.0
#: A step across the CE force's clip at 0 is refined when |V| exceeds this (L0/s) at either end.
AUTO_CLIP_MIN_V = 1e-2
#: A step refined across that clip starts from sub-steps h with h K |dG/dV| <= AUTO_CLIP_DAMPING_H (the CE
#: damping rate, the larger of the step's two ends; :func:`_refine_muscle`).
AUTO_CLIP_DAMPING_H = 1.0
#: The tolerances are per AUTO_TOL_STEP_S of simulated time: a step dt below it gets tolerances times
#: dt / AUTO_TOL_STEP_S, so that the errors summed over a trace do not grow as the step shrinks.
AUTO_TOL_STEP_S = 1e-3
#: Rosenbrock schemes: a step is redone in sub-steps when its velocity change exceeds IMPLAUSIBLE_FACTOR
#: times what the net forces at its two ends allow, plus IMPLAUSIBLE_G_F0 (F0) for the CE force inside
#: the step (:func:`_implausible`).
IMPLAUSIBLE_FACTOR = 10.0
IMPLAUSIBLE_G_F0 = 2.0

#: Mechanics sub-steps go through the lanes of the "ros2" step (ros2._ros2_step) while at least this many
#: muscles take the next one; fewer finish their step in place (the same bits). The lanes' loops run
#: 4 lanes x 2 interleaved (AVX2, _jit.py's interleave option): below 8 muscles they run scalar.
LANES_MIN_MUSCLES = 8
