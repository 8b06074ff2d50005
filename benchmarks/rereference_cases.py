"""Recompute, in place, the Radau references of the stored campaign cases (``tests/core/data/m*.npz``).

Needed after a change of ``vm_studio/reference/radau.py``. Every other field of a case (inputs, params,
step, info) is kept; the reference is integrated at ``info["reference_rtol"]`` when the case has one,
else at ``--rtol`` (default 1e-9, atol 1e-2 x rtol), with the integration cut at every sample as in the
campaign, and the tolerance used is recorded in ``info["reference_rtol"]``. The campaign's recorded
errors (``errors``, measured against the old reference) are dropped. Cases whose reference is not
Radau (``sdirk2_dt/64``) are left alone. A natural-continuous case whose activation is 0 throughout is
integrated in the natural mode (every mode is then the same passive muscle; Radau does not cover the
natural-continuous mode).

    python benchmarks/rereference_cases.py [--rtol 1e-9] [--jobs 2] [CASE.npz ...]

Prints, per case, the largest change of the reference force (F0), length (L0) and velocity (L0/s).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import campaign_cases as cc

from vm_studio.reference.radau import reference_simulate

REPO = Path(__file__).resolve().parents[1]
DATA = REPO / "tests" / "core" / "data"


def rereference(path: Path, rtol: float) -> str:
    """Recompute the reference of the case in ``path`` and rewrite the file; returns a report line."""
    case = cc.load_exported_case(path)
    if not case.reference_kind.startswith("radau"):
        return f"{path.name}: reference {case.reference_kind!r}, left alone"
    rtol = float(case.info.get("reference_rtol", rtol))
    params = case.params
    if params.recruitment_mode == "natural_continuous" and not np.any(case.activation):
        params = params.replace(recruitment_mode="natural")
    started = time.perf_counter()
    stim = cc.interpolant(case.t, case.stimulus_pps) if case.stimulus_pps is not None else None
    ref = reference_simulate(
        params,
        case.t,
        cc.interpolant(case.t, case.activation),
        cc.interpolant(case.t, case.path_m),
        stim,
        knots_s=case.t[1:-1],
        rtol=rtol,
        atol=1e-2 * rtol,
    )
    new = {
        "force_f0": ref.force_f0,
        "fascicle_length_l0": ref.fascicle_length_l0,
        "fascicle_velocity_l0_per_s": ref.fascicle_velocity_l0_per_s,
    }
    change = [float(np.max(np.abs(new[k] - case.reference[k]))) for k in new]
    cc.save_exported_case(
        path,
        replace(
            case,
            reference=new,
            reference_kind=f"radau rtol {rtol:g}",
            info={**case.info, "reference_rtol": rtol},
            errors={},
        ),
    )
    return (
        f"{path.name}: rtol {rtol:g}, {time.perf_counter() - started:.0f} s; reference moved by "
        f"{change[0]:.2e} F0, {change[1]:.2e} L0, {change[2]:.2e} L0/s"
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases", nargs="*", type=Path)
    parser.add_argument("--rtol", type=float, default=1e-9)
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    cases = args.cases or sorted(DATA.glob("m*.npz"))
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        for line in pool.map(rereference, cases, [args.rtol] * len(cases)):
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
