"""The stored Radau references (``stored_reference``): a stored trace is what Radau gives today, and a
reference whose inputs changed, or that is missing, fails with the command that regenerates it."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db
from vm_studio.reference.radau import reference_simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
import stored_reference as sr
from test_accuracy_all_muscles import DT_S, DURATION_S, activation

DATABASES = Path(__file__).resolve().parents[2] / "databases"


def _anconeus_case():
    """The inputs of test_accuracy_all_muscles' stored reference of anconeus (its cheapest)."""
    params = compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "anconeus")
    t = np.round(np.arange(0.0, DURATION_S + 0.5 * DT_S, DT_S), 12)
    samples = 0.98 * params.l0t_m + params.l0_m + 0.1 * params.l0_m * np.sin(3 * np.pi * t)

    def path(tt):
        return float(np.interp(tt, t, samples))

    return params, t, path, {"knots_s": t[1:-1], "rtol": 1e-8, "atol": 1e-10}


def test_a_stored_reference_is_what_radau_gives_today():
    params, t, path, options = _anconeus_case()
    stored = sr.stored_reference("all_muscles-anconeus", params, t, activation, path, **options)
    fresh = reference_simulate(params, t, activation, path, **options)
    for name in ("force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s"):
        assert np.max(np.abs(getattr(stored, name) - getattr(fresh, name))) <= 1e-9, name
    assert stored.n_segments == fresh.n_segments


@pytest.mark.parametrize("change", ["rtol", "parameter", "input"])
def test_a_reference_made_for_other_inputs_is_refused(change):
    params, t, path, options = _anconeus_case()
    if change == "rtol":
        options["rtol"] = 1e-7
    elif change == "parameter":
        params = params.replace(f0_n=params.f0_n * (1 + 1e-12))
    else:
        path = lambda tt, base=path: base(tt) + 1e-9  # noqa: E731
    with pytest.raises(pytest.fail.Exception, match=r"other inputs.*make_test_references"):
        sr.stored_reference("all_muscles-anconeus", params, t, activation, path, **options)


def test_a_missing_reference_names_the_command():
    params, t, path, options = _anconeus_case()
    with pytest.raises(pytest.fail.Exception, match=r"missing.*make_test_references"):
        sr.stored_reference("no-such-reference", params, t, activation, path, **options)
