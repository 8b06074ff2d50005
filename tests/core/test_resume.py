"""``simulate(resume=True)`` continues a run: a run cut into pieces gives the bits of one call, for every
scheme (auto's refinements included) and with the tendon going slack, so long runs can be streamed."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from vm_studio.core import MuscleBlock
from vm_studio.model.compile import compile_muscle
from vm_studio.model.storage import load_muscle_db

DATABASES = Path(__file__).resolve().parents[2] / "databases"


@pytest.fixture(scope="module")
def params():
    return compile_muscle(load_muscle_db(DATABASES / "human_arm.yaml"), "brachialis")


def _inputs(params):
    t = np.round(np.arange(0, 1201) * 1e-3, 12)
    lo, hi = params.path_length_range_m
    mid = 0.5 * (lo + hi)
    path = mid * (1.0 + 0.08 * np.sin(2 * np.pi * 1.5 * t))  # shortening fast enough to go slack
    act = np.where((t % 0.25) < 0.1, 0.9, 0.05)  # bursts
    return t, act, path


@pytest.mark.parametrize("scheme", ["auto", "ros2", "ros2_resolved", "sdirk2"])
def test_pieces_give_the_bits_of_one_call(params, scheme):
    t, act, path = _inputs(params)
    whole = MuscleBlock(params, scheme=scheme).simulate(t, act, path)
    block = MuscleBlock(params, scheme=scheme)
    cuts = [0, 137, 600, 601, 1200]
    for k, (a, b) in enumerate(itertools.pairwise(cuts)):
        r = block.simulate(t[a : b + 1], act[a : b + 1], path[a : b + 1], resume=k > 0)
        for name in ("force_n", "fascicle_length_l0", "fascicle_velocity_l0_per_s"):
            got = getattr(r, name)
            assert np.array_equal(got, getattr(whole, name)[a : b + 1]), (scheme, name, a, b)
    assert block.time_s == pytest.approx(t[-1])


def test_resume_needs_the_current_time(params):
    t, act, path = _inputs(params)
    block = MuscleBlock(params)
    with pytest.raises(RuntimeError, match="continues a run"):
        block.simulate(t[:10], act[:10], path[:10], resume=True)
    block.simulate(t[:10], act[:10], path[:10])
    with pytest.raises(ValueError, match="must be the current time"):
        block.simulate(t[20:30], act[20:30], path[20:30], resume=True)


def test_resume_does_not_count_the_shared_row_twice(params):
    t = np.round(np.arange(0, 21) * 1e-3, 12)
    lo, hi = params.path_length_range_m
    path = np.full_like(t, 0.5 * (lo + hi))
    act = np.full_like(t, 1.5)  # every sample saturated
    block = MuscleBlock(params)
    with pytest.warns(UserWarning):
        block.simulate(t[:11], act[:11], path[:11])
    block.simulate(t[10:], act[10:], path[10:], resume=True)
    assert block.activation_clipped_count == 21
