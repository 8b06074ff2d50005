"""Fitting fibre-type coefficients and muscle morphometry to recordings (docs/fitting.md).

Bounded nonlinear least squares (:func:`scipy.optimize.least_squares`, trust-region reflective) over the
residuals of every experiment together (:mod:`vm_studio.study.fit_model`), in coordinates scaled to the
bounds. The Jacobian is a forward difference (backward at an upper bound, or where the forward point
cannot be run) whose columns are evaluated in parallel as Dask tasks; every evaluation runs on the core.
``starts`` > 1 adds starts drawn from a Latin hypercube over the bounds; the lowest cost wins.

Uncertainty (:func:`parameter_statistics`): covariance ``s² (JᵀJ)⁻¹`` at the optimum with
``s² = 2 cost / (n - p)``, standard errors, 95 % intervals from Student's t with n - p degrees of freedom,
the correlation matrix, and the parameters the data cannot identify (a near-singular JᵀJ: the parameters
with weight in the right singular vectors of tiny singular values of the column-normalised Jacobian; or
an interval wider than the bounds).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vm_studio.study import fit_output
from vm_studio.study.fit_model import FitPayload, evaluate, make_fit_payload
from vm_studio.study.fit_output import FitError
from vm_studio.study.fitfile import Fit, load_fit

__all__ = [
    "FitError",
    "FitProgress",
    "FitResult",
    "fit_to_data",
    "parameter_statistics",
]

#: Relative step of the finite differences (of max(|x|, 1 % of the bounds' width)).
FD_RELATIVE_STEP = 1e-6
#: Forward and backward differences that differ by more than this fraction: one side crossed a
#: refinement decision of the error-controlled scheme (see jacobian_x).
FD_SIDES_RTOL = 0.1
#: The column-normalised Jacobian's singular values below this fraction of the largest mark
#: directions the data do not determine (condition number of JᵀJ above 1 / this²).
IDENTIFIABILITY_RTOL = 1e-4
#: Consecutive trial points the model cannot run before the fit is stopped as diverging.
MAX_FAILED_TRIALS = 8


@dataclass(frozen=True)
class FitProgress:
    """Progress of a running fit: model evaluations so far, the cost (½ Σ r²) of the last trial point
    and the best so far, the start being run."""

    evaluations: int
    cost: float
    best_cost: float
    start: int
    n_starts: int
    elapsed_s: float


@dataclass
class FitResult:
    """The outcome of :func:`fit_to_data` (also written as results.json; docs/fitting.md)."""

    status: str
    message: str
    names: tuple[str, ...]
    estimate: np.ndarray
    cost: float
    n_residuals: int
    evaluations: int
    statistics: dict | None
    experiments: list[dict]
    starts: list[dict]
    output: Path | None = None
    forces: list[np.ndarray] = field(default_factory=list, repr=False)

    @property
    def standard_error(self) -> np.ndarray | None:
        return None if self.statistics is None else np.asarray(self.statistics["standard_error"])

    @property
    def ci95(self) -> np.ndarray | None:
        """[p, 2] lower and upper ends of the 95 % intervals."""
        if self.statistics is None:
            return None
        return np.column_stack([self.statistics["ci95_low"], self.statistics["ci95_high"]])

    @property
    def unidentifiable(self) -> list[str]:
        return [] if self.statistics is None else list(self.statistics["unidentifiable"])


class _Stopped(Exception):  # noqa: N818 (a control-flow signal, never shown)
    """The fit stops: the model cannot be run near the current point."""


class _Cancelled(Exception):  # noqa: N818 (a control-flow signal, never shown)
    """The caller's ``should_stop`` turned True: the fit stops with the best point so far."""


class _Evaluator:
    """Evaluations of the payload on a Dask client, with the best point so far."""

    def __init__(
        self,
        client,
        payload: FitPayload,
        lower,
        upper,
        progress,
        n_starts: int,
        should_stop: Callable[[], bool] | None = None,
    ) -> None:
        self.client = client
        self.should_stop: Callable[[], bool] | None = should_stop
        self.payload_future = client.scatter(payload, broadcast=True, hash=False)
        self.lower, self.upper = lower, upper
        self.width = upper - lower
        self.progress = progress
        self.evaluations = 0
        self.best_cost = math.inf
        self.best_x: np.ndarray | None = None
        self.best_r: np.ndarray | None = None
        self.cache: dict[bytes, tuple[np.ndarray | None, str]] = {}
        self.jacobians: dict[bytes, np.ndarray] = {}
        self.start = 0
        self.n_starts = n_starts
        self.failed_in_row = 0
        self.t0 = time.perf_counter()
        self.last_cost = math.nan
        self._m = 0
        self.on_best: Callable[[np.ndarray, float], None] | None = None

    def run(self, points: list[np.ndarray], trial: bool = True) -> list[tuple[np.ndarray | None, str]]:
        """Evaluate ``points`` (in parallel); trial points (not the Jacobian's) may become the best."""
        from vm_studio.study import fit_model

        todo = [x for x in dict.fromkeys(x.tobytes() for x in points) if x not in self.cache]
        if todo:
            arrays = [np.frombuffer(key, dtype=np.float64).copy() for key in todo]
            futures = [
                self.client.submit(fit_model.evaluate, self.payload_future, x, pure=False) for x in arrays
            ]
            improved = False
            for x, (r, message) in zip(arrays, self._results(futures), strict=True):
                self.evaluations += 1
                self.cache[x.tobytes()] = (r, message)
                if r is not None and trial:
                    cost = 0.5 * float(r @ r)
                    if cost < self.best_cost:
                        self.best_cost, self.best_x, self.best_r = cost, x.copy(), r
                        improved = True
            if improved and self.on_best is not None:
                self.on_best(self.best_x, self.best_cost)
        out = [self.cache[x.tobytes()] for x in points]
        if len(self.cache) > 4096:
            self.cache.clear()
        return out

    def _results(self, futures) -> list:
        """The futures' results in order; on any interruption the futures are cancelled first."""
        try:
            return [future.result() for future in futures]
        except BaseException:
            with contextlib.suppress(Exception):
                self.client.cancel(futures)
            raise

    def close(self) -> None:
        """Release the scattered payload (the client may be the caller's)."""
        with contextlib.suppress(Exception):  # a closed or failing client: nothing left to release
            self.client.cancel([self.payload_future])

    def report(self) -> None:
        """Tell ``progress`` after an evaluation round; then stop if ``should_stop()`` says so."""
        if self.progress is not None:
            self.progress(
                FitProgress(
                    self.evaluations,
                    self.last_cost,
                    self.best_cost,
                    self.start,
                    self.n_starts,
                    time.perf_counter() - self.t0,
                )
            )
        if self.should_stop is not None and self.should_stop():
            raise _Cancelled

    # least_squares works on z in [0, 1]^p: x = lower + z * width
    def x_of(self, z) -> np.ndarray:
        return np.clip(self.lower + np.asarray(z, dtype=np.float64) * self.width, self.lower, self.upper)

    def fun(self, z) -> np.ndarray:
        x = self.x_of(z)
        ((r, message),) = self.run([x])
        if r is None:
            self.failed_in_row += 1
            self.last_cost = math.nan
            self.report()
            if self.failed_in_row >= MAX_FAILED_TRIALS:
                raise _Stopped(
                    f"the model could not be run at {self.failed_in_row} trial points in a row "
                    f"(last: {message})"
                )
            return np.full(self._m, np.nan)  # least_squares shrinks the trust region
        self.failed_in_row = 0
        self.last_cost = 0.5 * float(r @ r)
        self.report()
        return r

    def jacobian_x(self, x: np.ndarray) -> np.ndarray:
        """Finite-difference Jacobian d r / d x at ``x``: central differences where both sides are in the
        bounds and agree, else the smaller one-sided difference (forward; backward at the upper bound or
        where the forward point fails), its columns evaluated in parallel."""
        key = x.tobytes()
        if key in self.jacobians:
            return self.jacobians[key]
        ((r0, message),) = self.run([x])
        if r0 is None:
            raise _Stopped(f"the model could not be run at the point of the Jacobian: {message}")
        p = x.size
        h = FD_RELATIVE_STEP * np.maximum(np.abs(x), 0.01 * self.width)
        forward = np.where(x + h <= self.upper, h, -h)
        points = []
        for j in range(p):
            xj = x.copy()
            xj[j] += forward[j]
            points.append(xj)
        results = self.run(points, trial=False)
        retry = [j for j, (r, _) in enumerate(results) if r is None]
        if retry:
            back = []
            for j in retry:
                xj = x.copy()
                xj[j] -= forward[j]
                back.append(xj)
            for j, res in zip(retry, self.run(back, trial=False), strict=True):
                if res[0] is None:
                    raise _Stopped(
                        f"the model could not be run on either side of the point in the direction "
                        f"of parameter {j + 1}: {res[1]}"
                    )
                forward[j] = -forward[j]
                results[j] = res
        J = np.column_stack([(r - r0) / forward[j] for j, (r, _) in enumerate(results)])
        # the other side too: the default scheme's error control makes the force jump by about its
        # tolerances where a refinement decision flips between x and x + h, which is far more than h
        # moves it; a column whose two sides disagree keeps the smaller (flip-free) one, the others
        # become central differences
        self.report()  # a cancel takes effect before the second round
        other = [j for j in range(p) if self.lower[j] <= x[j] - forward[j] <= self.upper[j]]
        others = self.run([x - forward[j] * np.eye(p)[j] for j in other], trial=False) if other else []
        for j, (r2, _) in zip(other, others, strict=True):
            if r2 is None:
                continue
            d2 = (r0 - r2) / forward[j]
            d1 = J[:, j]
            n1, n2 = float(np.linalg.norm(d1)), float(np.linalg.norm(d2))
            if float(np.linalg.norm(d1 - d2)) <= FD_SIDES_RTOL * max(n1, n2):
                J[:, j] = 0.5 * (d1 + d2)
            elif n2 < n1:
                J[:, j] = d2
        if len(self.jacobians) > 64:
            self.jacobians.clear()
        self.jacobians[key] = J
        self.report()
        return J

    def jac(self, z) -> np.ndarray:
        return self.jacobian_x(self.x_of(z)) * self.width


def parameter_statistics(J: np.ndarray, r: np.ndarray, x: np.ndarray, names, lower, upper) -> dict:
    """Standard errors, 95 % intervals, correlation and identifiability at the optimum ``x``.

    ``J`` is d r / d x ([n, p]) and ``r`` the residuals there. See the module docstring."""
    from scipy import stats

    n, p = J.shape
    dof = n - p
    cost = 0.5 * float(r @ r)
    s2 = 2.0 * cost / dof if dof > 0 else math.nan
    norms = np.linalg.norm(J, axis=0)
    safe = np.where(norms > 0.0, norms, 1.0)
    Js = J / safe
    _, sv, vt = np.linalg.svd(Js, full_matrices=False)
    largest = sv[0] if sv.size and sv[0] > 0 else 1.0
    small = sv <= IDENTIFIABILITY_RTOL * largest
    condition = float(largest / sv[-1]) if sv[-1] > 0 else math.inf
    suspects: list[int] = [j for j in range(p) if norms[j] == 0.0]
    for k in np.flatnonzero(small):
        weights = vt[k] ** 2
        suspects += [j for j in range(p) if weights[j] > 0.05]
    # covariance from the pseudo-inverse on the determined directions; the parameters with weight in an
    # undetermined direction get an infinite variance
    with np.errstate(divide="ignore", invalid="ignore"):
        inv_sv2 = np.where(small, 0.0, 1.0 / np.where(sv > 0.0, sv, 1.0) ** 2)
        cov_s = (vt.T * inv_sv2) @ vt
        covariance = s2 * cov_s / np.outer(safe, safe)
        undetermined = sorted(set(suspects))
        covariance[undetermined, :] = np.nan
        covariance[:, undetermined] = np.nan
        se = np.sqrt(np.diag(covariance))
        se[undetermined] = np.inf
        corr = covariance / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    np.fill_diagonal(corr, 1.0)
    t = float(stats.t.ppf(0.975, dof)) if dof > 0 else math.nan
    low, high = x - t * se, x + t * se
    width = upper - lower
    wide = [j for j in range(p) if not (2.0 * t * se[j] <= width[j])]
    unidentifiable = sorted(set(suspects) | set(wide))
    correlated = [
        (names[i], names[j], float(corr[i, j]))
        for i in range(p)
        for j in range(i + 1, p)
        if np.isfinite(corr[i, j]) and abs(corr[i, j]) > 0.99
    ]
    return {
        "degrees_of_freedom": dof,
        "residual_variance": s2,
        "t_975": t,
        "standard_error": se.tolist(),
        "ci95_low": low.tolist(),
        "ci95_high": high.tolist(),
        "covariance": np.where(np.isfinite(covariance), covariance, np.nan).tolist(),
        "correlation": corr.tolist(),
        "singular_values_normalised": sv.tolist(),
        "condition_number": condition,
        "unidentifiable": [names[j] for j in unidentifiable],
        "unidentifiable_reason": {
            names[j]: (
                "the data do not depend on it"
                if norms[j] == 0.0
                else "JᵀJ is near-singular in its direction"
                if j in suspects
                else "its 95 % interval is wider than its bounds"
            )
            for j in unidentifiable
        },
        "strongly_correlated": correlated,
        # combinations of the normalised parameters (x_j × |J_j|) the data leave undetermined
        "undetermined_directions": [
            {names[j]: float(vt[k, j]) for j in range(p) if vt[k, j] ** 2 > 0.05}
            for k in np.flatnonzero(small)
        ],
    }


def _latin_hypercube(n: int, lower, upper, seed: int) -> list[np.ndarray]:
    from scipy.stats import qmc

    if n <= 0:
        return []
    u = qmc.LatinHypercube(d=lower.size, seed=seed).random(n)
    return [lower + row * (upper - lower) for row in u]


def fit_to_data(
    fit: Fit | str | Path,
    output: str | Path | None = None,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    starts: int | None = None,
    progress: Callable[[FitProgress], None] | None = None,
    log: Callable[[str], None] | None = None,
    connect_timeout_s: float = 10.0,
    should_stop: Callable[[], bool] | None = None,
) -> FitResult:
    """Estimate the fit file's parameters from its recordings and write the output folder.

    Parameters
    ----------
    fit : Fit or path of a fit file (format ``vm-studio-fit``)
    output : folder for results.json, report.md, estimates.csv, plots and fitted databases (created;
        a folder that already holds a fit is refused). None: write nothing.
    client, scheduler, workers, connect_timeout_s
        Where to run, as :func:`vm_studio.study.run_study` (the caller's client is not closed; default a
        LocalCluster with ``workers`` single-threaded processes).
    starts : int, optional
        Number of starts (default: the file's ``starts``): the file's start values, then points of a
        Latin hypercube over the bounds (seeded with the file's ``seed``).
    progress : callable(FitProgress), optional
        Called after every evaluation round.
    log : callable(str), optional
        One-line messages (dashboard, start results, files written).
    should_stop : callable() -> bool, optional
        Checked after every evaluation round (after ``progress``); True stops the fit with the best point
        so far, which is returned (and written) with the status ``cancelled`` (the GUI's Cancel button,
        docs/fitting.md "In the editors"). Intervals are given when the Jacobian at that point is known.

    Returns
    -------
    FitResult
        ``status`` is ``converged``, ``max_evaluations`` (stopped by the evaluation budget) or, with the
        best point kept and written, ``cancelled`` (``should_stop``), ``interrupted`` (KeyboardInterrupt
        is re-raised after writing) or ``failed`` (FitError is raised after writing).

    Raises
    ------
    VMFileError, FitError, KeyboardInterrupt
        FitError also when ``should_stop`` stops the fit before any point was evaluated.
    """
    from scipy.optimize import least_squares

    from vm_studio.study.runner import dashboard_text, dask_client_for

    if not isinstance(fit, Fit):
        fit = load_fit(fit)
    log = log or (lambda _message: None)
    n_starts = starts if starts is not None else fit.starts
    if n_starts < 1:
        raise FitError(f"the number of starts must be >= 1, got {n_starts}")
    out = fit_output.FitOutput(output, fit) if output is not None else None
    payload = make_fit_payload(fit)
    names = tuple(p.name for p in fit.parameters)
    lower = np.array([p.lower for p in fit.parameters])
    upper = np.array([p.upper for p in fit.parameters])
    first = np.array([p.start for p in fit.parameters])
    x0s = [first, *_latin_hypercube(n_starts - 1, lower, upper, fit.seed)]
    started = fit_output.now()
    start_records: list[dict] = []
    status, message = "failed", ""
    evaluator = None
    interrupted = False
    diverged = ""
    try:
        with dask_client_for(client, scheduler, workers, connect_timeout_s, log) as dask_client:
            log(dashboard_text(dask_client))
            evaluator = _Evaluator(dask_client, payload, lower, upper, progress, n_starts, should_stop)
            evaluator._m = fit.n_residuals
            if out is not None:
                evaluator.on_best = out.write_best
            try:
                if should_stop is not None and should_stop():  # cancelled while the cluster started
                    raise _Cancelled
                ((r0, why),) = evaluator.run([first])
                if r0 is None:
                    raise FitError(f"the model cannot be run at the start values: {why}")
                status = "converged"
                for k, x0 in enumerate(x0s):
                    evaluator.start = k + 1
                    evaluator.failed_in_row = 0
                    z0 = np.clip((x0 - lower) / (upper - lower), 0.0, 1.0)
                    before = evaluator.evaluations
                    try:
                        res = least_squares(
                            evaluator.fun,
                            z0,
                            jac=evaluator.jac,
                            bounds=(0.0, 1.0),
                            method="trf",
                            max_nfev=fit.max_evaluations,
                            x_scale=1.0,
                        )
                    except ValueError as exc:
                        if "initial point" not in str(exc):
                            raise
                        start_records.append(
                            {"start": k + 1, "x0": x0.tolist(), "status": "cannot run", "cost": None}
                        )
                        log(f"start {k + 1}/{n_starts}: the model cannot be run there; skipped")
                        continue
                    except _Stopped as exc:  # this start diverged; the others may not
                        diverged = str(exc)
                        start_records.append(
                            {"start": k + 1, "x0": x0.tolist(), "status": "diverged", "cost": None}
                        )
                        log(f"start {k + 1}/{n_starts}: diverged ({diverged})")
                        continue
                    state = "converged" if res.status > 0 else "max_evaluations"
                    start_records.append(
                        {
                            "start": k + 1,
                            "x0": x0.tolist(),
                            "estimate": evaluator.x_of(res.x).tolist(),
                            "cost": float(res.cost),
                            "status": state,
                            "message": str(res.message),
                            "evaluations": evaluator.evaluations - before,
                        }
                    )
                    log(f"start {k + 1}/{n_starts}: cost {res.cost:.6g} ({state}, {res.nfev} trial points)")
                ran = [s for s in start_records if s["cost"] is not None]
                if ran:
                    status = min(ran, key=lambda s: s["cost"])["status"]
                elif diverged:
                    raise _Stopped(diverged)
                # the Jacobian at the best point, for the intervals (usually cached)
                _jac_or_none(evaluator, log)
            finally:
                evaluator.close()
    except KeyboardInterrupt:
        status, message, interrupted = (
            "interrupted",
            "interrupted (Ctrl-C); the best point so far is kept",
            True,
        )
    except _Cancelled:
        status, message = "cancelled", "cancelled; the best point so far is kept"
    except _Stopped as exc:
        status, message = "failed", f"the fit diverged: {exc}"
    if evaluator is None or evaluator.best_x is None:
        if interrupted:
            raise KeyboardInterrupt
        if status == "cancelled":
            raise FitError("the fit was cancelled before any point was evaluated")
        raise FitError(message or "the fit did not evaluate any point")
    x = evaluator.best_x
    r = evaluator.best_r
    J = evaluator.jacobians.get(x.tobytes())
    statistics = parameter_statistics(J, r, x, names, lower, upper) if J is not None else None
    forces = _forces_at(payload, x)
    result = FitResult(
        status=status,
        message=message,
        names=names,
        estimate=x.copy(),
        cost=float(evaluator.best_cost),
        n_residuals=int(r.size),
        evaluations=evaluator.evaluations,
        statistics=statistics,
        experiments=fit_output.experiment_scores(fit, forces),
        starts=start_records,
        output=Path(output) if output is not None else None,
        forces=forces,
    )
    if out is not None:
        for line in out.write_all(result, started):
            log(line)
    if interrupted:
        raise KeyboardInterrupt
    if status == "failed":
        kept = f"; the best point so far (cost {result.cost:.6g}) is written to {output}" if output else ""
        raise FitError(message + kept)
    return result


def _jac_or_none(evaluator: _Evaluator, log) -> None:
    if evaluator.best_x is None or evaluator.best_x.tobytes() in evaluator.jacobians:
        return
    try:
        evaluator.jacobian_x(evaluator.best_x)
    except _Stopped as exc:
        log(f"no intervals: {exc}")


def _forces_at(payload: FitPayload, x: np.ndarray) -> list[np.ndarray]:
    from vm_studio.study.fit_model import model_forces

    return model_forces(payload, x)


def evaluate_locally(payload: FitPayload, x) -> tuple[np.ndarray | None, str]:
    """:func:`vm_studio.study.fit_model.evaluate` in this process (tests, scripts)."""
    return evaluate(payload, np.asarray(x, dtype=np.float64))
