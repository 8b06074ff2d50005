"""The default scheme ("auto", error-controlled) against stored Radau references of hard cases.

Each ``tests/core/data/*.npz`` holds one case of the accuracy campaign (``benchmarks/accuracy_campaign.py
--export-worst``; the two ``slack_reengage_*`` cases by ``benchmarks/make_slack_cases.py``;
``m0012-passive_stretch-1ms`` from the campaign's cache, the mode set to natural for Radau: its
activation is 0 throughout, so every mode is the same passive muscle): the cases with reference kind
"radau rtol ..." carry scipy Radau references recomputed at rtol 1e-9, or the tighter
``info["reference_rtol"]``, by ``benchmarks/rereference_cases.py``; those of kind "radau_sampled rtol
..." the compiled Radau reference (``vm_studio/reference/radau_sampled.py``, the same within 1e-7 F0,
tests/core/test_radau_sampled.py; the only one for natural_continuous muscles). Each file holds
the input samples on the user's grid (linear in between, the core's convention), the compiled
``BlockParameters`` and the reference traces, so that no Radau integration runs here.

Limits (max over the trace): |dF| <= 0.1 % F0, |dL| <= 0.1 % L0, |dV| <= 0.03 L0/s at the stored step
(1 ms unless the case says otherwise), and no worse at dt = 0.5, 0.25 and 0.1 ms. A case whose reference is
ill-conditioned (``info["ref_sensitivity_f0"]`` or ``info["sensitivity_f0"]``: the reference force moves
by more than 0.1 % F0 when the initial state is perturbed by 1e-6) is held to 0.5 % F0 and is exempt from
the length/velocity limits.

``GAPS`` lists each (case, step) the default does not meet, with the errors measured (strict xfail).
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import BlockParameters, MuscleBlock

DATA = Path(__file__).resolve().parent / "data"
CASES = sorted(DATA.glob("*.npz"))
LIMIT_F0, LIMIT_L0, LIMIT_V, LIMIT_ILL_F0 = 1e-3, 1e-3, 0.03, 5e-3
#: (case, step as a fraction of the stored one) -> what the default gives there, for a case the default
#: does not meet (strict xfail: the test fails as soon as one of them passes, so the list cannot go
#: stale). These are the cases of the 300-muscle campaign where the default is over a 1 ms limit
#: (README, "Accuracy on hard inputs"), all at 2 ms and held here to the 1 ms limits (each within the
#: 0.3 % F0 required at 2 ms).
GAPS: dict[tuple[str, float], str] = {
    ("m0098-fast_length_changes-2ms", 1.0): "0.115 % F0, 0.0012 % L0, 0.00718 L0/s",
    ("m0119-passive_stretch-2ms", 1.0): "0.0937 % F0, 0.0024 % L0, 0.0327 L0/s",
    ("m0216-fast_length_changes-2ms", 1.0): "0.145 % F0, 0.004 % L0, 0.0141 L0/s",
    ("m0262-fast_length_changes-2ms", 1.0): "0.176 % F0, 0.00076 % L0, 0.0156 L0/s",
}


def _load(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        case = {key: z[key].copy() for key in z.files}
    case["params"] = BlockParameters.from_literal(ast.literal_eval(str(case["params_literal"])))
    case["info"] = json.loads(str(case["info_json"]))
    case["stimulus"] = case["stimulus_pps"] if bool(case["has_stimulus"]) else None
    return case


def _errors(case: dict, dt: float, scheme: str = "auto", stride: int = 1) -> tuple[float, float, float]:
    t = case["t"][::stride]
    stim = case["stimulus"][::stride] if case["stimulus"] is not None else None
    got = MuscleBlock(case["params"], dt=dt, scheme=scheme).simulate(
        t, case["activation"][::stride], case["path_m"][::stride], stim
    )
    for name in ("force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s"):
        assert np.all(np.isfinite(getattr(got, name))), name
    return (
        float(np.max(np.abs(got.force_f0 - case["ref_force_f0"][::stride]))),
        float(np.max(np.abs(got.fascicle_length_l0 - case["ref_fascicle_length_l0"][::stride]))),
        float(
            np.max(np.abs(got.fascicle_velocity_l0_per_s - case["ref_fascicle_velocity_l0_per_s"][::stride]))
        ),
    )


def _ill_conditioned(case: dict) -> bool:
    info = case["info"]  # the campaign's export names it ref_sensitivity_f0 (NaN: not computed)
    return float(info.get("ref_sensitivity_f0", info.get("sensitivity_f0", 0.0))) > LIMIT_F0


def _params(fractions):
    out = []
    for p in CASES:
        for fraction in fractions:
            reason = GAPS.get((p.stem, fraction))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            out.append(pytest.param(p, fraction, marks=marks, id=f"{p.stem}-{fraction}"))
    return out


@pytest.mark.parametrize(("path", "fraction"), _params([1.0]))
def test_default_scheme_within_the_limits_at_the_stored_step(path, fraction):
    case = _load(path)
    d_f, d_l, d_v = _errors(case, float(case["dt"]) * fraction)
    if _ill_conditioned(case):
        assert d_f <= LIMIT_ILL_F0, (d_f, case["info"])
    else:
        assert d_f <= LIMIT_F0, (d_f, d_l, d_v, case["info"])
        assert d_l <= LIMIT_L0 and d_v <= LIMIT_V, (d_f, d_l, d_v, case["info"])


@pytest.mark.parametrize(("path", "fraction"), _params([0.5, 0.25, 0.1]))
def test_default_scheme_at_smaller_steps_is_no_worse(path, fraction):
    case = _load(path)
    dt = float(case["dt"])
    d_f, d_l, d_v = _errors(case, dt * fraction)
    limit_f = LIMIT_ILL_F0 if _ill_conditioned(case) else LIMIT_F0
    assert d_f <= limit_f, (fraction, d_f)
    if not _ill_conditioned(case):
        assert d_l <= LIMIT_L0 and d_v <= LIMIT_V, (fraction, d_l, d_v)


@pytest.mark.parametrize("mode", ["natural", "natural_no_leff"])
def test_slack_tendon_reengagement(mode):
    """The small slow muscle whose tendon goes slack under activation on each shortening half-cycle. At
    each re-engagement the fascicle shortens onto an FV-limited CE force of ~0 and the CE engages inside
    a step; the ROS2 sub-steps where it does are redone with the unclipped CE's Jacobian (ros2.py; without
    that redo the fixed-step "ros2" misses the re-engagement by 1.6-2.2 % F0). Both the fixed "ros2" and
    the error-controlled default are within the limits at 1 ms, the default within 0.3 % F0 at 2 ms."""
    case = _load(DATA / f"slack_reengage_{mode}.npz")
    assert float(np.min(case["ref_force_f0"][500:])) < 1e-6  # the tendon really goes slack
    for scheme in ("ros2", "auto"):
        d_f, d_l, d_v = _errors(case, 1e-3, scheme=scheme)
        assert d_f <= LIMIT_F0 and d_l <= LIMIT_L0 and d_v <= LIMIT_V, (scheme, d_f, d_l, d_v)
    d_f2, _d_l2, _d_v2 = _errors(case, 2e-3, stride=2)
    assert d_f2 <= 3e-3, d_f2
