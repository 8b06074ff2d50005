"""Seeded, resumable, randomised accuracy campaign of the fixed-step schemes against a tight reference.

    python benchmarks/accuracy_campaign.py --muscles 300 --seed 1 --schemes auto,ros2,ros2_resolved,sdirk2 \\
        --out benchmarks/results/campaign.csv [--resume] [--dt 0.001] [--workers N] [--limit-cases K] \\
        [--cases ID,...]
    python benchmarks/accuracy_campaign.py --out benchmarks/results/campaign.csv --report-only
    python benchmarks/accuracy_campaign.py --out benchmarks/results/campaign.csv --report-only \\
        --export-worst 10 benchmarks/results/worst

Cases
-----
Case 0 is the built-in slack/re-engagement case (:func:`campaign_cases.slack_case_muscle` driven by
:func:`campaign_cases.slack_builtin`); it is always included. Muscles 1..N are
``campaign_cases.random_muscle(numpy.random.default_rng([seed, i]))``, each run through every scenario of
:func:`campaign_cases.applicable_scenarios`; scenario ``s`` of muscle ``i`` draws its parameters from
``default_rng([seed, i, code(s)])``, so a case's inputs depend only on (seed, i, s, dt). Time steps:
with ``--dt a,b,...`` every case runs at exactly those steps; without it every case runs at 1 ms and a
subset (each (muscle, scenario) pair with probability ``--multi-dt-fraction``, drawn from
``default_rng([seed, i, code(s), 99])``; case 0 always) also at 0.5 and 2 ms. ``--limit-cases K`` keeps
the first K cases of that list (so ``--limit-cases 40 --resume`` extends a ``--limit-cases 20`` run);
``--cases ID,ID`` keeps the named cases (a rerun of the worst of an earlier run).

Reference
---------
Radau IIA (:func:`vm_studio.reference.radau_sampled.reference_simulate_sampled`, compiled,
``--rtol``/``--atol``, default 1e-9/1e-11) on the same input samples the schemes get, linear in between,
with every sample time as a knot, for every recruitment mode. It reproduces the scipy implementation
(:mod:`vm_studio.reference.radau`, which does not cover natural_continuous recruitment) on the stored
cases of tests/core/data within 1e-7 F0 (tests/core/test_radau_sampled.py; 2.8e-8 measured) at
1/10-1/300 of its cost; on natural_continuous muscles the kernel's "sdirk2" converges to it as the step
shrinks. A reference that raises RuntimeError is recorded (status ``reference_failed``, one row per
scheme) and the campaign goes on; so does a Radau run over its wall-time budget (``--ref-budget``,
default 900 s). References are cached under ``--refs`` (default: ``refs/`` next to ``--out``) as .npz
files named by a SHA-256 of the case (compiled parameters, input samples, reference kind, tolerances,
source of the reference code), so a resumed run or a later run with more schemes does not recompute
them; the cache files also hold the inputs and the parameters (``params.to_literal()`` text) of the
case. A cached failure is recomputed only if it was a budget failure and the budget grew. Where "auto"
is over a limit, the reference is recomputed at 1e-3 times the tolerances (VERIFY_FACTOR) and the
tighter one stands for every scheme of the case: ``ref_kind`` then says so, with how far apart the two
were.

Conditioning
------------
Each reference is rerun with the initial fascicle length 1e-6 L0 longer and the same inputs (the Radau
reference takes the initial length as an argument). ``ref_sensitivity_f0`` is max |F_perturbed - F_ref|
over the rows after row 0 (row 0 is the perturbation itself); a case with sensitivity above 0.1 % F0 is
ill-conditioned, and its force limit is 0.5 % F0 instead of 0.1 %. The rerun is made only for a case
where some scheme's force error is over 0.1 % F0 (or not finite): elsewhere the sensitivity cannot
change a verdict, and it stays NaN ("not computed"), which counts as well-conditioned.
``--no-conditioning`` skips the rerun everywhere (every case well-conditioned).

Output
------
One CSV row per (case, scheme), appended and flushed when the case is done (the schemes of one case are
written together, after its reference); ``--resume`` skips the (case, scheme) rows already in the CSV.
Columns: case and scheme identity, ``muscle_scheme`` (what the block reports it integrates with),
``status`` (ok / nonfinite / scheme_error / reference_failed), max |dF| (F0), |dL| (L0), |dV| (L0/s)
over the trace, the time of the worst force error, the scheme's wall time, the reference's kind, wall
time and sensitivity, a hash of the vm_studio/core sources at the worker's start, the muscle's
parameters and the scenario's drawn parameters. A non-finite scheme output gets infinite errors.
At the end (and with ``--report-only``) a summary per scheme is printed and written to
``<out>_summary.csv``: median, 99th percentile (nearest rank above) and maximum of each error, the
number of cases over the limits (0.1 % F0, 0.1 % L0, 0.03 L0/s; 0.5 % F0 for ill-conditioned cases), the
ill-conditioned cases apart, and the 10 worst cases by force error with their parameters.
``--export-worst K DIR`` writes the K worst cases of scheme "auto" (by force error) as .npz files
readable by :func:`campaign_cases.load_exported_case` (inputs, dt, params, reference traces).
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import csv
import hashlib
import json
import math
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import campaign_cases as cc

from vm_studio.core import BlockParameters, MuscleBlock
from vm_studio.reference.radau_sampled import ReferenceBudgetError, reference_simulate_sampled

REPO = Path(__file__).resolve().parents[1]
DEFAULT_SCHEMES = ("auto", "ros2", "ros2_resolved", "sdirk2")
ALL_DTS = (0.5e-3, 1e-3, 2e-3)
BASE_DT = 1e-3
LIMIT_FORCE_F0 = 1e-3
LIMIT_FORCE_ILL_F0 = 5e-3
LIMIT_LENGTH_L0 = 1e-3
LIMIT_VELOCITY_L0_PER_S = 0.03
ILL_CONDITIONED_F0 = 1e-3
PERTURBATION_L0 = 1e-6
#: Bumped when the content of a cached reference changes meaning (part of the cache key).
REFERENCE_VERSION = 3
#: A Radau reference at which "auto" is over a limit is recomputed at this factor times rtol and atol
#: (run_case); the tighter one stands.
VERIFY_FACTOR = 1e-3
MULTI_DT_SEED_TAG = 99
#: Radau tolerances. The stored scipy references of tests/core/data are at rtol 1e-9; the compiled
#: reference at rtol 1e-9 is within 2.8e-8 F0 of them, at 1e-12 within 2e-9 (docs/numerics.md,
#: "Reference integrations"); a 34-unit slack case costs 3.6 s at 1e-9.
DEFAULT_RTOL = 1e-9
DEFAULT_ATOL = 1e-11

CASE_FIELDS = ["case_id", "muscle_index", "scenario", "dt_s"]
RESULT_FIELDS = [
    "scheme", "muscle_scheme", "status", "finite", "max_df_f0", "max_dl_l0", "max_dv_l0_per_s",
    "t_worst_f_s", "wall_s", "n_samples",
    "ref_kind", "ref_status", "ref_wall_s", "ref_segments", "ref_sensitivity_f0", "ref_perturbation_l0",
    "ill_conditioned", "ref_force_min_f0", "ref_force_max_f0", "ref_key", "core_hash", "message",
]  # fmt: skip
MUSCLE_FIELDS = [
    "muscle", "fiber_db", "mode", "mass_g", "l0_cm", "l0t_cm", "l0t_over_l0", "path_lmax_cm",
    "fascicle_lmax_l0", "ur", "types", "n_units", "f0_n", "tendon_stiffness_f0_per_l0", "draws",
]  # fmt: skip
CSV_FIELDS = CASE_FIELDS + RESULT_FIELDS + MUSCLE_FIELDS + ["scenario_info"]
ERROR_KEYS = ("max_df_f0", "max_dl_l0", "max_dv_l0_per_s")


# =============================================================================== cases
@dataclass(frozen=True)
class CaseSpec:
    """One (muscle, scenario, dt) of the campaign; everything else is rebuilt from it."""

    case_id: str
    muscle_index: int
    scenario: str
    dt: float
    seed: int


def _dt_tag(dt: float) -> str:
    return f"{dt * 1e3:g}ms"


def _muscle(seed: int, index: int) -> tuple[dict, BlockParameters]:
    if index == 0:
        return cc.slack_case_muscle()
    return cc.random_muscle(np.random.default_rng([seed, index]), name=f"m{index:04d}")


def case_list(n_muscles: int, seed: int, dts=None, multi_dt_fraction: float = 0.25) -> list[CaseSpec]:
    """The campaign's cases in order (see the module docstring); ``dts`` None = 1 ms + subset."""
    out = []

    def add(index, scenario, chosen):
        for dt in chosen:
            out.append(CaseSpec(f"m{index:04d}-{scenario}-{_dt_tag(dt)}", index, scenario, float(dt), seed))

    add(0, "slack_builtin", ALL_DTS if dts is None else dts)
    for index in range(1, n_muscles + 1):
        _info, params = _muscle(seed, index)
        for name in cc.applicable_scenarios(params):
            if dts is not None:
                chosen = dts
            else:
                code = cc.SCENARIOS[name][0]
                multi = (
                    np.random.default_rng([seed, index, code, MULTI_DT_SEED_TAG]).random() < multi_dt_fraction
                )
                chosen = ALL_DTS if multi else (BASE_DT,)
            add(index, name, chosen)
    return out


def build_case(spec: CaseSpec):
    """(muscle info, params, Scenario) of a case."""
    info, params = _muscle(spec.seed, spec.muscle_index)
    if spec.scenario == "slack_builtin":
        scenario = cc.slack_builtin(params, spec.dt)
    else:
        code, fn = cc.SCENARIOS[spec.scenario]
        scenario = fn(params, spec.dt, np.random.default_rng([spec.seed, spec.muscle_index, code]))
    return info, params, scenario


# =============================================================================== reference
#: The kind of every reference (the compiled Radau IIA covers every recruitment mode); cached with it.
REFERENCE_KIND = "radau"


def reference_key(params: BlockParameters, sc: cc.Scenario, kind: str, rtol: float, atol: float) -> str:
    """SHA-256 (24 hex digits) of everything the reference traces depend on: parameters, input samples,
    kind, tolerances and the source of the code computing it (vm_studio/reference/radau_sampled.py)."""
    h = hashlib.sha256()
    h.update(_source_hash(REPO / "vm_studio" / "reference" / "radau_sampled.py").encode())
    h.update(json.dumps(params.to_literal(), sort_keys=True).encode())
    for arr in (
        sc.t,
        sc.activation,
        sc.path_m,
        sc.stimulus_pps if sc.stimulus_pps is not None else np.zeros(0),
    ):
        h.update(np.ascontiguousarray(arr, dtype=np.float64).tobytes())
        h.update(b"|")
    h.update(f"{kind}|{rtol!r}|{atol!r}|{sc.dt!r}|{REFERENCE_VERSION}".encode())
    return h.hexdigest()[:24]


def _radau(params, sc: cc.Scenario, rtol, atol, initial_length_l0_value=None, budget_s=math.inf):
    r = reference_simulate_sampled(
        params,
        sc.t,
        sc.activation,
        sc.path_m,
        sc.stimulus_pps,
        rtol=rtol,
        atol=atol,
        initial_length_l0_value=initial_length_l0_value,
        budget_s=budget_s,
    )
    return r.force_f0, r.fascicle_length_l0, r.fascicle_velocity_l0_per_s, r.n_segments


def _save_npz_atomic(path: Path, **arrays) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez_compressed(f, **arrays)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _load_ref(path: Path) -> dict | None:
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except Exception:
        return None


def _retry(rec: dict | None, budget_s: float) -> bool:
    """A cached record is recomputed if missing or unreadable, or if it failed on a smaller budget."""
    if rec is None:
        return True
    return (
        str(rec["status"]) == "failed" and bool(rec["budget_failure"]) and float(rec["budget_s"]) < budget_s
    )


def get_reference(
    params, info, sc: cc.Scenario, spec: CaseSpec, ref_dir: Path, rtol, atol, conditioning, budget_s=math.inf
):
    """The case's reference record (cached on disk): a dict with ``status`` ("ok"/"failed"), ``message``,
    ``kind``, ``force_f0``/``fascicle_length_l0``/``fascicle_velocity_l0_per_s``, ``wall_s``,
    ``segments``, ``sensitivity_f0`` (NaN if not computed or failed), ``perturbation_l0``, ``key``.

    Each Radau run gets ``budget_s`` wall seconds; a run over budget fails like a Radau failure (cached,
    recomputed by a later call with a larger budget).
    """
    kind = REFERENCE_KIND
    key = reference_key(params, sc, kind, rtol, atol)
    path = ref_dir / f"{key}.npz"
    rec = _load_ref(path) if path.exists() else None
    changed = False
    if _retry(rec, budget_s):
        t_start = time.perf_counter()
        over_budget = False
        try:
            f, length, v, segments = _radau(params, sc, rtol, atol, budget_s=budget_s)
            status, message = "ok", ""
        except RuntimeError as exc:
            over_budget = isinstance(exc, ReferenceBudgetError)
            n = sc.t.shape[0]
            f = length = v = np.full(n, np.nan)
            segments, status, message = -1, "failed", f"{type(exc).__name__}: {exc}"
        rec = {
            "status": np.array(status),
            "message": np.array(message),
            "kind": np.array(kind),
            "force_f0": f,
            "fascicle_length_l0": length,
            "fascicle_velocity_l0_per_s": v,
            "wall_s": np.array(time.perf_counter() - t_start),
            "segments": np.array(segments),
            "sensitivity_f0": np.array(np.nan),
            "sensitivity_status": np.array("not computed"),
            "perturbation_l0": np.array(np.nan),
            "sensitivity_wall_s": np.array(np.nan),
            "case_id": np.array(spec.case_id),
            "dt": np.array(sc.dt),
            "t": sc.t,
            "activation": sc.activation,
            "path_m": sc.path_m,
            "has_stimulus": np.array(sc.stimulus_pps is not None),
            "stimulus_pps": sc.stimulus_pps if sc.stimulus_pps is not None else np.zeros(0),
            "params_literal": np.array(repr(params.to_literal())),
            "info_json": np.array(json.dumps({**info, "scenario": sc.name, **sc.info}, default=str)),
            "rtol": np.array(rtol),
            "atol": np.array(atol),
            "budget_s": np.array(budget_s),
            "budget_failure": np.array(over_budget),
        }
        changed = True
    if conditioning and str(rec["status"]) == "ok" and str(rec["sensitivity_status"]) == "not computed":
        t_start = time.perf_counter()
        achieved = PERTURBATION_L0
        try:
            l1 = float(rec["fascicle_length_l0"][0]) + PERTURBATION_L0
            f1, _l, _v, _s = _radau(params, sc, rtol, atol, initial_length_l0_value=l1, budget_s=budget_s)
            rec["sensitivity_f0"] = np.array(float(np.max(np.abs(f1[1:] - rec["force_f0"][1:]))))
            rec["sensitivity_status"] = np.array("ok")
        except RuntimeError as exc:
            rec["sensitivity_status"] = np.array(f"failed: {exc}")
        rec["perturbation_l0"] = np.array(achieved)
        rec["sensitivity_wall_s"] = np.array(time.perf_counter() - t_start)
        changed = True
    if changed:
        _save_npz_atomic(path, **rec)
    out = {k: (v.item() if isinstance(v, np.ndarray) and v.ndim == 0 else v) for k, v in rec.items()}
    out["key"] = key
    return out


# =============================================================================== schemes
def _source_hash(*paths: Path) -> str:
    h = hashlib.sha256()
    for p in paths:
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def core_hash() -> str:
    """SHA-256 (12 hex digits) of the vm_studio/core sources, the kernel package included, read once per
    process at its first call (the workers call it at start-up, right after importing the core)."""
    global _CORE_HASH
    if _CORE_HASH is None:
        _CORE_HASH = _source_hash(*sorted((REPO / "vm_studio" / "core").rglob("*.py")))
    return _CORE_HASH


_CORE_HASH = None
_WARMED = False


def _warmup_muscles() -> list[BlockParameters]:
    """Small muscles covering every recruitment mode, several types and units (numba compiles some
    paths only when a batch needs them)."""
    out = [cc.slack_case_muscle()[1]]
    comp = {"SS": (0.2, 2), "S": (0.4, 3), "F": (0.4, 2)}
    for mode in cc.RECRUITMENT_MODES:
        c = {k: (x, 1) for k, (x, _n) in comp.items()} if mode == "natural_continuous" else comp
        out.append(cc.build_muscle("human", 50.0, 5.0, 10.0, 1.3, 0.7, c, mode, f"warmup_{mode}")[1])
    return out


def _worker_init(schemes=DEFAULT_SCHEMES) -> None:
    """Compile (numba) ``schemes`` and the Radau reference on every warm-up muscle, so that wall times
    exclude compilation; note the core hash."""
    global _WARMED
    core_hash()
    _WARMED = True
    for params in _warmup_muscles():
        t = np.array([0.0, 1e-3, 2e-3, 3e-3])
        path = np.full(4, cc.rest_path_m(params)) + np.array([0.0, 1e-4, 2e-4, 1e-4])
        stim = np.full(4, 20.0) if params.recruitment_mode == "fes" else None
        for scheme in schemes:
            # an unknown scheme is reported by each case, not here
            with contextlib.suppress(Exception):
                MuscleBlock(params, dt=1e-3, scheme=scheme).simulate(
                    t, np.array([0.0, 0.5, 1.0, 1.0]), path, stim
                )
        reference_simulate_sampled(params, t, np.array([0.0, 0.5, 1.0, 1.0]), path, stim)


def run_scheme(params, sc: cc.Scenario, scheme: str, ref: dict) -> dict:
    """Run one scheme on the case and compare with the reference traces; a dict of RESULT_FIELDS.

    The scheme runs twice on a fresh block; ``wall_s`` is the shorter wall time, and a second run that
    differs from the first in any bit is reported in ``message`` ("not reproducible").
    """
    row = {"scheme": scheme, "n_samples": int(sc.t.shape[0])}
    try:
        runs, walls = [], []
        for _ in range(2):
            block = MuscleBlock(params, dt=sc.dt, scheme=scheme)
            t_start = time.perf_counter()
            runs.append(block.simulate(sc.t, sc.activation, sc.path_m, sc.stimulus_pps))
            walls.append(time.perf_counter() - t_start)
        row["muscle_scheme"] = block.muscle_scheme
        row["wall_s"] = min(walls)
        r = runs[0]
        same = all(
            np.array_equal(getattr(runs[0], k), getattr(runs[1], k), equal_nan=True)
            for k in ("force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s")
        )
    except Exception as exc:  # a core failure is a result of the campaign, not a reason to stop it
        row.update(status="scheme_error", finite=False, message=f"{type(exc).__name__}: {exc}")
        for k in ERROR_KEYS:
            row[k] = math.inf
        return row
    outs = (r.force_f0, r.fascicle_length_l0, r.fascicle_velocity_l0_per_s)
    refs = (ref["force_f0"], ref["fascicle_length_l0"], ref["fascicle_velocity_l0_per_s"])
    finite = all(bool(np.all(np.isfinite(o))) for o in outs)
    row["finite"] = finite
    for key, o, rf in zip(ERROR_KEYS, outs, refs, strict=True):
        d = np.abs(o - rf)
        row[key] = float(np.max(d)) if np.all(np.isfinite(d)) else math.inf
    df = np.abs(outs[0] - refs[0])
    bad = ~np.isfinite(df)
    row["t_worst_f_s"] = float(sc.t[np.argmax(bad)] if bad.any() else sc.t[np.argmax(df)])
    row["status"] = "ok" if finite else "nonfinite"
    notes = []
    if not finite:
        first = int(np.argmax(~np.isfinite(outs[0]) | ~np.isfinite(outs[1]) | ~np.isfinite(outs[2])))
        notes.append(f"first non-finite output at t = {sc.t[first]:.6g} s (row {first})")
    if not same:
        notes.append("not reproducible: a second run on a fresh block gave different outputs")
    row["message"] = "; ".join(notes)
    return row


def run_case(
    spec: CaseSpec,
    schemes,
    ref_dir: str,
    rtol: float,
    atol: float,
    conditioning: bool,
    budget_s: float = math.inf,
) -> list[dict]:
    """Reference (cached) plus every scheme of ``schemes`` for one case: the CSV rows."""
    if not _WARMED:
        _worker_init(schemes)
    info, params, sc = build_case(spec)
    ref = get_reference(params, info, sc, spec, Path(ref_dir), rtol, atol, False, budget_s)
    rows = []
    for scheme in schemes:
        if ref["status"] != "ok":
            row = {"scheme": scheme, "status": "reference_failed", "message": ref["message"]}
        else:
            row = run_scheme(params, sc, scheme, ref)
        rows.append(row)
    # The sensitivity decides only which force limit applies to a scheme over LIMIT_FORCE_F0, so the
    # perturbed rerun is made only for a case where some scheme is over it (or not finite).
    if conditioning and any(_over_base_force_limit(row) for row in rows):
        ref = get_reference(params, info, sc, spec, Path(ref_dir), rtol, atol, True, budget_s)
    sens = float(ref["sensitivity_f0"])
    ref_kind = str(ref["kind"])
    # A Radau reference at which the default is over a limit is verified at VERIFY_FACTOR times the
    # tolerances: a verdict against the default must not rest on the reference's own error.
    verify = ref["status"] == "ok" and ref_kind == REFERENCE_KIND and VERIFY_FACTOR < 1.0
    if verify and any(r["scheme"] == "auto" and _over_any_limit(r, sens) for r in rows):
        tight = get_reference(
            params, info, sc, spec, Path(ref_dir), rtol * VERIFY_FACTOR, atol * VERIFY_FACTOR, False, budget_s
        )
        if tight["status"] == "ok":
            shift = float(np.max(np.abs(tight["force_f0"] - ref["force_f0"])))
            ref_kind = f"radau (verified at rtol {rtol * VERIFY_FACTOR:g}: {shift:.2e} F0 from rtol {rtol:g})"
            tight["sensitivity_f0"], tight["perturbation_l0"] = ref["sensitivity_f0"], ref["perturbation_l0"]
            ref = tight
            rows = [run_scheme(params, sc, r["scheme"], ref) for r in rows]
    common = {
        "case_id": spec.case_id,
        "muscle_index": spec.muscle_index,
        "scenario": spec.scenario,
        "dt_s": spec.dt,
        "ref_kind": ref_kind,
        "ref_status": ref["status"],
        "ref_wall_s": float(ref["wall_s"])
        + (0.0 if math.isnan(ref["sensitivity_wall_s"]) else float(ref["sensitivity_wall_s"])),
        "ref_segments": int(ref["segments"]),
        "ref_sensitivity_f0": sens,
        "ref_perturbation_l0": float(ref["perturbation_l0"]),
        "ill_conditioned": bool(sens > ILL_CONDITIONED_F0),
        "ref_key": ref["key"],
        "core_hash": core_hash(),
        **{k: info.get(k, "") for k in MUSCLE_FIELDS},
        "scenario_info": json.dumps(sc.info, sort_keys=True),
    }
    if ref["status"] == "ok":
        common["ref_force_min_f0"] = float(np.min(ref["force_f0"]))
        common["ref_force_max_f0"] = float(np.max(ref["force_f0"]))
    return [{**common, **row} for row in rows]


def _over_any_limit(row: dict, sensitivity_f0: float) -> bool:
    """True if a scheme row is over a limit of item 1 (force for the case's conditioning, length,
    velocity), not finite, or failed."""
    limit_f = LIMIT_FORCE_ILL_F0 if sensitivity_f0 > ILL_CONDITIONED_F0 else LIMIT_FORCE_F0
    errors = [row.get(k, math.inf) for k in ERROR_KEYS]
    if not all(isinstance(e, float) and math.isfinite(e) for e in errors):
        return True
    return errors[0] > limit_f or errors[1] > LIMIT_LENGTH_L0 or errors[2] > LIMIT_VELOCITY_L0_PER_S


def _over_base_force_limit(row: dict) -> bool:
    """True if a scheme row is over the well-conditioned force limit, not finite, or failed."""
    if row.get("status") == "reference_failed":
        return False
    df = row.get("max_df_f0", math.inf)
    return not (isinstance(df, float) and df <= LIMIT_FORCE_F0)


# =============================================================================== CSV
def read_rows(path: Path) -> list[dict]:
    if not path.exists() or path.stat().st_size == 0:
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _fmt(value):
    if isinstance(value, float):
        return repr(value)
    return value


def _num(row: dict, key: str) -> float:
    try:
        return float(row.get(key, "nan"))
    except (TypeError, ValueError):
        return math.nan


def _true(value) -> bool:
    return str(value) in ("True", "true", "1")


# =============================================================================== summary
def _stats(values: np.ndarray) -> tuple[float, float, float]:
    if values.size == 0:
        return (math.nan,) * 3
    return (
        float(np.percentile(values, 50, method="higher")),
        float(np.percentile(values, 99, method="higher")),
        float(np.max(values)),
    )


#: Columns of the printed per-scheme table: (title, summary key, width, format).
_TABLE = (
    ("scheme", "scheme", 15, "<"),
    ("group", "group", 6, "<"),
    ("n", "n", 5, ">"),
    ("dF med", "max_df_f0_median", 10, ".2e"),
    ("p99", "max_df_f0_p99", 10, ".2e"),
    ("max", "max_df_f0_max", 10, ".2e"),
    ("dL med", "max_dl_l0_median", 10, ".2e"),
    ("p99", "max_dl_l0_p99", 10, ".2e"),
    ("max", "max_dl_l0_max", 10, ".2e"),
    ("dV med", "max_dv_l0_per_s_median", 10, ".2e"),
    ("p99", "max_dv_l0_per_s_p99", 10, ".2e"),
    ("max", "max_dv_l0_per_s_max", 10, ".2e"),
    (">F", "over_force", 4, ">"),
    (">L", "over_length", 4, ">"),
    (">V", "over_velocity", 4, ">"),
    ("any", "over_any", 4, ">"),
    ("nan", "nonfinite", 4, ">"),
    ("err", "scheme_errors", 4, ">"),
    ("wall ms", "wall_ms_median", 9, ".2f"),
)


def _cell(value, width: int, fmt: str) -> str:
    if fmt in ("<", ">"):
        return f"{value!s:{fmt}{width}}"
    return f"{value:>{width}{fmt}}"


def _group_summary(scheme: str, group: str, g: list[dict]) -> dict:
    limit_f = LIMIT_FORCE_ILL_F0 if group == "ill" else LIMIT_FORCE_F0
    e = {k: np.array([_num(r, k) for r in g]) for k in ERROR_KEYS}
    over_f = e["max_df_f0"] > limit_f
    over_l = e["max_dl_l0"] > LIMIT_LENGTH_L0
    over_v = e["max_dv_l0_per_s"] > LIMIT_VELOCITY_L0_PER_S
    walls = np.array([_num(r, "wall_s") for r in g])
    walls = walls[np.isfinite(walls)]
    rec = {"scheme": scheme, "group": group, "n": len(g), "limit_force_f0": limit_f}
    for k in ERROR_KEYS:
        rec[f"{k}_median"], rec[f"{k}_p99"], rec[f"{k}_max"] = _stats(e[k])
    rec["over_force"] = int(over_f.sum())
    rec["over_length"] = int(over_l.sum())
    rec["over_velocity"] = int(over_v.sum())
    rec["over_any"] = int((over_f | over_l | over_v).sum())
    rec["nonfinite"] = sum(r["status"] == "nonfinite" for r in g)
    rec["scheme_errors"] = sum(r["status"] == "scheme_error" for r in g)
    rec["wall_ms_median"] = float(np.median(walls) * 1e3) if walls.size else math.nan
    return rec


def _force_limit(row: dict, ill: set | None = None) -> float:
    """The force limit of a row: of its case (``ill``, the ill-conditioned case ids), else of the row."""
    is_ill = row["case_id"] in ill if ill is not None else _true(row.get("ill_conditioned"))
    return LIMIT_FORCE_ILL_F0 if is_ill else LIMIT_FORCE_F0


def _describe(r: dict) -> str:
    return (
        f"{r['mode']}, {r['fiber_db']} {r['types']} ({r['n_units']} units), mass {_num(r, 'mass_g'):.3g} g, "
        f"L0 {_num(r, 'l0_cm'):.3g} cm, L0T/L0 {_num(r, 'l0t_over_l0'):.3g}, "
        f"Lmax {_num(r, 'fascicle_lmax_l0'):.3f} L0, Ur {_num(r, 'ur'):.3f}, "
        f"tendon {_num(r, 'tendon_stiffness_f0_per_l0'):.3g} F0/L0, ref {r['ref_kind']}; "
        f"{r.get('scenario_info', '')}"
    )


def summarize(rows: list[dict], schemes=None, worst: int = 10, out=sys.stdout) -> list[dict]:
    """Print the per-scheme summary of CSV ``rows`` to ``out``; return the summary-CSV rows.

    Per scheme and conditioning group ("well", "ill"): median / p99 / max of each error over the cases
    whose reference succeeded (non-finite outputs and exceptions count as infinite errors), the counts
    over the limits, non-finite outputs, exceptions and the median wall time; then the maximum force error
    per scenario, the ill-conditioned and reference-failed cases, and the ``worst`` cases per scheme.
    """
    schemes = schemes or sorted({r["scheme"] for r in rows}, key=lambda s: (s not in DEFAULT_SCHEMES, s))
    cases = {r["case_id"] for r in rows}
    failed = {r["case_id"] for r in rows if r["status"] == "reference_failed"}
    ill = {r["case_id"] for r in rows if _true(r.get("ill_conditioned"))}
    usable = [r for r in rows if r["status"] in ("ok", "nonfinite", "scheme_error")]

    def p(*a):
        print(*a, file=out)

    n_sens = len({r["case_id"] for r in rows if math.isfinite(_num(r, "ref_sensitivity_f0"))})
    p(
        f"\n{len(cases)} cases: {len(failed)} reference-failed, {len(ill)} ill-conditioned (the reference "
        f"moves > {ILL_CONDITIONED_F0:.1%} F0 for a {PERTURBATION_L0:g} L0 initial-length perturbation; "
        f"sensitivity known for {n_sens} cases, among them every case where a scheme is over "
        f"{LIMIT_FORCE_F0:.1%} F0)"
    )
    hashes = {}
    for r in rows:
        hashes[r.get("core_hash") or "?"] = hashes.get(r.get("core_hash") or "?", 0) + 1
    p("core sources (hash: rows): " + ", ".join(f"{h}: {n}" for h, n in hashes.items()))
    if len(hashes) > 1:
        p("WARNING: rows from different core versions are mixed (use --core-hash to select one)")
    ref_walls = {r["case_id"]: _num(r, "ref_wall_s") for r in usable}
    rw = np.array([w for w in ref_walls.values() if math.isfinite(w)])
    if rw.size:
        p(
            f"reference wall time per case (both runs, as first computed): median {np.median(rw):.1f} s, "
            f"max {rw.max():.1f} s, total {rw.sum() / 60:.1f} min"
        )
    summary = []
    header = " ".join(_cell(title, w, "<" if f == "<" else ">") for title, _k, w, f in _TABLE)
    p("\n" + header)
    p("-" * len(header))
    for scheme in schemes:
        srows = [r for r in usable if r["scheme"] == scheme]
        for group in ("well", "ill"):
            g = [r for r in srows if (r["case_id"] in ill) == (group == "ill")]
            if not g and group == "ill":
                continue
            rec = _group_summary(scheme, group, g)
            summary.append(rec)
            p(" ".join(_cell(rec[k], w, f) for _t, k, w, f in _TABLE))
    p(
        f"dF in F0, dL in L0, dV in L0/s. Limits: force {LIMIT_FORCE_F0:.1%} F0 "
        f"({LIMIT_FORCE_ILL_F0:.1%} when ill-conditioned), length {LIMIT_LENGTH_L0:.1%} L0, velocity "
        f"{LIMIT_VELOCITY_L0_PER_S:g} L0/s; nan = non-finite output, err = exception."
    )
    p("\nmax |dF| (F0) by scenario [cases over the force limit / cases]")
    p(f"{'scenario':<24}" + "".join(f"{s:>24}" for s in schemes))
    for s in sorted({r["scenario"] for r in rows}):
        cells = []
        for scheme in schemes:
            g = [r for r in usable if r["scheme"] == scheme and r["scenario"] == s]
            if not g:
                cells.append(f"{'-':>24}")
                continue
            df = np.array([_num(r, "max_df_f0") for r in g])
            over = int((df > np.array([_force_limit(r, ill) for r in g])).sum())
            cells.append(f"{df.max():>14.2e} [{over:>3}/{len(g):>3}]")
        p(f"{s:<24}" + "".join(cells))
    if ill:
        p("\nill-conditioned cases (force limit 0.5 % F0)")
        for cid in sorted(ill):
            g = [r for r in usable if r["case_id"] == cid]
            errs = ", ".join(f"{r['scheme']} {_num(r, 'max_df_f0'):.2e}" for r in g)
            sens = _num(g[0], "ref_sensitivity_f0") if g else math.nan
            p(f"  {cid}: sensitivity {sens:.2e} F0; dF {errs}")
    if failed:
        p("\nreference-failed cases")
        for cid in sorted(failed):
            r0 = next(r for r in rows if r["case_id"] == cid)
            p(f"  {cid}: {(r0.get('message') or '')[:200]}")
    for scheme in schemes:
        g = sorted((r for r in usable if r["scheme"] == scheme), key=lambda r: -_num(r, "max_df_f0"))
        if not g:
            continue
        p(f"\nworst {min(worst, len(g))} cases of {scheme} by force error")
        for r in g[:worst]:
            flags = ", ILL" if r["case_id"] in ill else ""
            p(
                f"  {r['case_id']:<36} dF {_num(r, 'max_df_f0'):.2e} at {_num(r, 't_worst_f_s'):.3f} s, "
                f"dL {_num(r, 'max_dl_l0'):.2e}, dV {_num(r, 'max_dv_l0_per_s'):.2e}, {r['status']}{flags}, "
                f"ran {r.get('muscle_scheme', '')}"
            )
            p(f"      {_describe(r)}")
            if r.get("message"):
                p(f"      {r['message'][:200]}")
    return summary


def write_summary_csv(path: Path, summary: list[dict]) -> None:
    if not summary:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]))
        w.writeheader()
        for rec in summary:
            w.writerow({k: _fmt(v) for k, v in rec.items()})


def summary_path(out: Path) -> Path:
    return out.with_name(out.stem + "_summary.csv")


# =============================================================================== export
def export_worst(
    rows: list[dict], k: int, directory: Path, ref_dir: Path, scheme: str = "auto"
) -> list[Path]:
    """Write the ``k`` worst cases of ``scheme`` (by force error) as ExportedCase .npz files."""
    g = [r for r in rows if r["scheme"] == scheme and r["status"] in ("ok", "nonfinite", "scheme_error")]
    g.sort(key=lambda r: -_num(r, "max_df_f0"))
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for r in g[:k]:
        rec = _load_ref(ref_dir / f"{r['ref_key']}.npz")
        if rec is None:
            print(
                f"export: no cached reference for {r['case_id']} ({r['ref_key']}), skipped", file=sys.stderr
            )
            continue
        errors = {
            o["scheme"]: {key: _num(o, key) for key in ERROR_KEYS}
            for o in rows
            if o["case_id"] == r["case_id"] and o["status"] != "reference_failed"
        }
        params = BlockParameters.from_literal(ast.literal_eval(str(rec["params_literal"])))
        case = cc.ExportedCase(
            case_id=r["case_id"],
            dt=float(rec["dt"]),
            t=rec["t"],
            activation=rec["activation"],
            path_m=rec["path_m"],
            stimulus_pps=rec["stimulus_pps"] if bool(rec["has_stimulus"]) else None,
            params=params,
            reference={
                k2: rec[k2] for k2 in ("force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s")
            },
            reference_kind=str(rec["kind"]),
            info={**json.loads(str(rec["info_json"])), "ref_sensitivity_f0": float(rec["sensitivity_f0"])},
            errors=errors,
        )
        target = directory / f"{r['case_id']}.npz"
        cc.save_exported_case(target, case)
        written.append(target)
    return written


# =============================================================================== main
def _progress(done: int, total: int, started: float, extra: str = "") -> None:
    elapsed = time.time() - started
    eta = elapsed / done * (total - done) if done else math.nan
    fmt = lambda s: "?" if not math.isfinite(s) else f"{int(s // 60)}m{int(s % 60):02d}s"  # noqa: E731
    sys.stderr.write(f"\rcases {done}/{total}  elapsed {fmt(elapsed)}  ETA {fmt(eta)}  {extra[:60]:<60}")
    sys.stderr.flush()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--muscles", type=int, default=300, help="number of random muscles (default 300)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--schemes", default=",".join(DEFAULT_SCHEMES))
    ap.add_argument("--out", type=Path, default=REPO / "benchmarks" / "results" / "campaign.csv")
    ap.add_argument(
        "--refs", type=Path, default=None, help="reference cache folder (default: refs/ next to --out)"
    )
    ap.add_argument("--resume", action="store_true", help="skip (case, scheme) rows already in --out")
    ap.add_argument("--overwrite", action="store_true", help="start --out afresh if it exists")
    ap.add_argument(
        "--dt", default=None, help="comma list of steps (s) for every case (default: 1 ms + subset)"
    )
    ap.add_argument(
        "--multi-dt-fraction",
        type=float,
        default=0.25,
        help="without --dt: fraction of (muscle, scenario) pairs also run at 0.5 and 2 ms",
    )
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--limit-cases", type=int, default=None, help="keep only the first K cases of the list")
    ap.add_argument(
        "--cases",
        default=None,
        help="keep only these case ids (comma-separated: m0038-isometric_step-1ms,...)",
    )
    ap.add_argument("--rtol", type=float, default=DEFAULT_RTOL)
    ap.add_argument("--atol", type=float, default=DEFAULT_ATOL)
    ap.add_argument("--no-conditioning", action="store_true", help="skip the perturbed reference rerun")
    ap.add_argument(
        "--ref-budget",
        type=float,
        default=900.0,
        help="wall seconds per Radau run before the case counts as reference-failed (default 900)",
    )
    ap.add_argument("--report-only", action="store_true", help="read --out and print the summary")
    ap.add_argument("--export-worst", nargs=2, metavar=("K", "DIR"), default=None)
    ap.add_argument("--worst", type=int, default=10, help="worst cases listed per scheme (default 10)")
    ap.add_argument("--core-hash", default=None, help="summarise only the rows of this core_hash")
    args = ap.parse_args(argv)
    out: Path = args.out
    ref_dir: Path = args.refs or out.parent / "refs"
    schemes = [s.strip() for s in args.schemes.split(",") if s.strip()]

    if not args.report_only:
        dts = None if args.dt is None else tuple(float(x) for x in args.dt.split(","))
        cases = case_list(args.muscles, args.seed, dts, args.multi_dt_fraction)
        if args.limit_cases is not None:
            cases = cases[: args.limit_cases]
        if args.cases:
            wanted = {c.strip() for c in args.cases.split(",") if c.strip()}
            unknown = wanted - {c.case_id for c in cases}
            if unknown:
                print(f"--cases: not cases of this campaign: {', '.join(sorted(unknown))}", file=sys.stderr)
                return 2
            cases = [c for c in cases if c.case_id in wanted]
        existing = read_rows(out)
        if existing and not (args.resume or args.overwrite):
            print(
                f"{out} exists: use --resume to continue it or --overwrite to start afresh", file=sys.stderr
            )
            return 2
        if args.overwrite:
            existing = []
        done = {(r["case_id"], r["scheme"]) for r in existing}
        todo = []
        for spec in cases:
            missing = [s for s in schemes if (spec.case_id, s) not in done]
            if missing:
                todo.append((spec, missing))
        out.parent.mkdir(parents=True, exist_ok=True)
        ref_dir.mkdir(parents=True, exist_ok=True)
        fieldnames = CSV_FIELDS
        if existing:
            with open(out, newline="") as f:
                fieldnames = next(csv.reader(f))
        mode = "a" if existing else "w"
        print(
            f"{len(cases)} cases, {len(todo)} to run ({len(cases) - len(todo)} done), schemes {schemes}, "
            f"workers {args.workers}, references in {ref_dir}",
            file=sys.stderr,
        )
        started = time.time()
        with open(out, mode, newline="") as f:
            writer = csv.DictWriter(f, fieldnames=fieldnames, extrasaction="ignore")
            if mode == "w":
                writer.writeheader()
                f.flush()

            def write(rows):
                for row in rows:
                    writer.writerow({k: _fmt(v) for k, v in row.items()})
                f.flush()
                os.fsync(f.fileno())

            job_args = (str(ref_dir), args.rtol, args.atol, not args.no_conditioning, args.ref_budget)
            n_done = 0
            _progress(0, len(todo), started)
            if args.workers <= 1:
                _worker_init(schemes)
                for spec, missing in todo:
                    write(run_case(spec, missing, *job_args))
                    n_done += 1
                    _progress(n_done, len(todo), started, spec.case_id)
            else:
                pool = ProcessPoolExecutor(
                    max_workers=args.workers, initializer=_worker_init, initargs=(tuple(schemes),)
                )
                with pool:
                    futures = {
                        pool.submit(run_case, spec, missing, *job_args): spec for spec, missing in todo
                    }
                    missing_of = {spec.case_id: missing for spec, missing in todo}
                    try:
                        for fut in as_completed(futures):
                            spec = futures[fut]
                            try:
                                rows = fut.result()
                            except Exception as exc:  # a worker crash: report it and carry on
                                rows = [
                                    {
                                        "case_id": spec.case_id,
                                        "muscle_index": spec.muscle_index,
                                        "scenario": spec.scenario,
                                        "dt_s": spec.dt,
                                        "scheme": s,
                                        "status": "scheme_error",
                                        "message": f"worker: {type(exc).__name__}: {exc}",
                                    }
                                    for s in missing_of[spec.case_id]
                                ]
                            write(rows)
                            n_done += 1
                            _progress(n_done, len(todo), started, spec.case_id)
                    except KeyboardInterrupt:
                        pool.shutdown(wait=False, cancel_futures=True)
                        raise
            sys.stderr.write("\n")
        print(f"campaign: {len(todo)} cases in {time.time() - started:.1f} s wall", file=sys.stderr)

    rows = read_rows(out)
    if args.core_hash:
        rows = [r for r in rows if r.get("core_hash") == args.core_hash]
    if not rows:
        print(
            f"no rows in {out}" + (f" with core hash {args.core_hash}" if args.core_hash else ""),
            file=sys.stderr,
        )
        return 1
    summary = summarize(rows, worst=args.worst)
    write_summary_csv(summary_path(out), summary)
    print(f"\nsummary written to {summary_path(out)}")
    if args.export_worst:
        k, directory = int(args.export_worst[0]), Path(args.export_worst[1])
        written = export_worst(rows, k, directory, ref_dir)
        print(f"exported {len(written)} worst 'auto' cases to {directory}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
