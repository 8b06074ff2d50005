"""Regenerate ``tests/core/data/slack_reengage_{natural,natural_no_leff}.npz``: the slack-tendon case.

A small single-unit slow muscle (human S type, 5 g, L0 4 cm, L0T 6 cm, path Lmax 11.2 cm, Ur 0.4) driven
for 3 s by activation 0.3 - 0.3 cos(2 pi 1.5 t) and path L0T + L0 + 4 mm sin(2 pi t), sampled at 1 ms
(linear in between). On each shortening half-cycle the tendon goes slack while the unit is active, the
fascicle shortens freely at ~2 L0/s and then re-engages the tendon. Reference: Radau (rtol 1e-10,
atol 1e-12, the integration cut at every sample). Takes ~2-5 minutes per mode.

    python benchmarks/make_slack_cases.py [--out tests/core/data]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import campaign_cases as cc

from vm_studio.reference.fixtures import mixed_muscle
from vm_studio.reference.radau import reference_simulate

REPO = Path(__file__).resolve().parents[1]


def slack_case(mode: str) -> cc.ExportedCase:
    params = mixed_muscle(
        mass_g=5.0, l0_cm=4.0, l0t_cm=6.0, path_lmax_cm=4.0 * 1.3 + 6.0, ur=0.4, composition=(("S", 1.0, 1),),
        mode=mode,
    )  # fmt: skip
    dt = 1e-3
    t = np.round(np.arange(0.0, 3.0 + dt / 2, dt), 12)
    activation = 0.3 - 0.3 * np.cos(2 * np.pi * 1.5 * t)
    path = params.l0t_m + params.l0_m + 0.004 * np.sin(2 * np.pi * t)
    ref = reference_simulate(
        params,
        t,
        lambda tt: float(np.interp(tt, t, activation)),
        lambda tt: float(np.interp(tt, t, path)),
        knots_s=t[1:-1],
        rtol=1e-10,
        atol=1e-12,
    )
    return cc.ExportedCase(
        case_id=f"slack_reengage_{mode}",
        dt=dt,
        t=t,
        activation=activation,
        path_m=path,
        stimulus_pps=None,
        params=params,
        reference={
            "force_f0": ref.force_f0,
            "fascicle_length_l0": ref.fascicle_length_l0,
            "fascicle_velocity_l0_per_s": ref.fascicle_velocity_l0_per_s,
        },
        reference_kind="radau",
        info={
            "muscle": "human S, 1 unit, 5 g, L0 4 cm, L0T 6 cm, Ur 0.4",
            "activation": "0.3 - 0.3 cos(2 pi 1.5 t)",
            "path_m": "L0T + L0 + 0.004 sin(2 pi t)",
            "radau": "rtol 1e-10, atol 1e-12, knots at every sample",
        },
        errors={},
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=REPO / "tests" / "core" / "data")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for mode in ("natural", "natural_no_leff"):
        start = time.perf_counter()
        case = slack_case(mode)
        cc.save_exported_case(args.out / f"{case.case_id}.npz", case)
        print(f"{case.case_id}: {time.perf_counter() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
