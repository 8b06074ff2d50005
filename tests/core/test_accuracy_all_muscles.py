"""The schemes ("sdirk2", "ros2" and the default "auto") at 1 ms vs the Radau reference for every
shipped muscle (decisions 8).

Every muscle of databases/human_arm.yaml and databases/feline_hindlimb.yaml, natural mode: activation
0.5 + 0.4 sin(2 pi t), path = 0.98 L0T + L0 (fascicle near 1 L0) plus 0.1 L0 sin(3 pi t), 0.15 s. The
reference gets the same piecewise-linear path the fixed-step kernel sees (linear between the 1 ms
samples, cut at every sample): with a very short tendon (pectoralis_major_clavicular, L0T 0.3 cm) the
force follows the path at ~1300 F0 per L0, so the 1 ms linear interpolation of a smooth path alone
is worth ~0.15 % F0 there - an input-sampling error, not an integration error.

The references are stored test data (``stored_reference``; regenerate with
``python benchmarks/make_test_references.py``).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import MuscleBlock
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stored_reference import stored_reference

DATABASES = Path(__file__).resolve().parents[2] / "databases"
DURATION_S = 0.15
DT_S = 1e-3
LIMIT_F0 = 1e-3


def _muscles():
    out = []
    for name in ("human_arm.yaml", "feline_hindlimb.yaml"):
        db = load_muscle_db(DATABASES / name)
        out += [(db, m.name) for m in db.muscles]
    return out


MUSCLES = _muscles()
assert len({name for _db, name in MUSCLES}) == len(MUSCLES)  # a muscle's name keys its stored reference


def activation(t):
    return 0.5 + 0.4 * np.sin(2 * np.pi * t)


#: pectoralis_major_clavicular (L0T 0.3 cm) has a lightly damped ~1 kHz tendon-mass mode: "sdirk2" resolves
#: it with mechanics sub-steps of omega h <= 0.2 (kernel.MECH_OMEGA_H), measured 0.082 % F0 max at 7 ms
#: (0.172 % with omega h <= 0.5); "ros2_resolved" (gamma = 1 - 1/sqrt 2, spectral radius x h <= 0.1 always)
#: 0.028 %.
#: "ros2" does not meet it: 2.9 % F0 max, flat down to dt = 0.125 ms (see the kernel docstring). "auto"
#: (the default) integrates this muscle with "ros2_resolved" (its tendon is ~1336 F0 per L0 stiff), every
#: other shipped muscle with "ros2".
_KNOWN_FAILURES = {
    "sdirk2": set(),
    "ros2": {"pectoralis_major_clavicular"},
    "ros2_resolved": set(),
    "auto": set(),
}
SCHEMES = ("sdirk2", "ros2", "ros2_resolved", "auto")


def _param(db, name, scheme):
    marks = [pytest.mark.xfail(strict=True, reason="short-tendon ringing, see _KNOWN_FAILURES")]
    return pytest.param(
        db, name, scheme, id=f"{scheme}-{name}", marks=marks if name in _KNOWN_FAILURES[scheme] else []
    )


@pytest.mark.parametrize(
    "db,name,scheme", [_param(db, name, scheme) for scheme in SCHEMES for db, name in MUSCLES]
)
def test_scheme_within_0_1_percent_f0_at_1_ms(db, name, scheme):
    params = compile_muscle(db, name)
    t = np.round(np.arange(0.0, DURATION_S + 0.5 * DT_S, DT_S), 12)
    samples = 0.98 * params.l0t_m + params.l0_m + 0.1 * params.l0_m * np.sin(3 * np.pi * t)

    def path(tt):
        return float(np.interp(tt, t, samples))

    ref = _reference(db, name, params, t, samples, path)
    assert np.ptp(ref.force_f0) > 0.1  # a non-trivial trace
    got = MuscleBlock(params, dt=DT_S, scheme=scheme).simulate(t, activation(t), samples)
    assert np.max(np.abs(got.force_f0 - ref.force_f0)) <= LIMIT_F0


_REFERENCES = {}


def _reference(db, name, params, t, samples, path):
    """The stored Radau reference of a muscle, read once for all schemes."""
    if name not in _REFERENCES:
        _REFERENCES[name] = stored_reference(
            f"all_muscles-{name}", params, t, activation, path, knots_s=t[1:-1], rtol=1e-8, atol=1e-10
        )
    return _REFERENCES[name]
