"""The output folder of a fit (docs/fitting.md "Outputs").

Every file is written under a temporary name and renamed when complete, so a file is either absent or
whole. ``best.json`` holds the best point so far while the fit runs (a killed fit keeps it); at the end
(also after Ctrl-C or a diverging run, from the best point so far) come ``estimates.csv``,
``correlation.csv``, one plot per experiment (``fit_<name>.png`` / ``.svg``: measured and fitted force,
residuals), the fitted databases (``fitted_fiber_types.yaml``, ``fitted_muscles.yaml``) whose comments
record the fit, ``results.json`` and ``report.md``. A folder that already holds a fit is refused, so
nothing written by an earlier fit is lost.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as _dt
import io
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from vm_studio.model.storage import atomic_write_text
from vm_studio.study.output import StudyError


class FitError(StudyError):
    """An expected failure of a fit (bad folder, a model that cannot run, a diverging run): one line."""


__all__ = ["FitOutput", "experiment_scores", "now"]

FIBER_COPY = "fitted_fiber_types.yaml"
MUSCLE_COPY = "fitted_muscles.yaml"
#: best.json is rewritten at most this often while a fit improves, in s.
BEST_INTERVAL_S = 1.0


def now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _fmt(x: float, digits: int = 6) -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a" if x is None or math.isnan(x) else ("inf" if x > 0 else "-inf")
    return f"{x:.{digits}g}"


def experiment_scores(fit, forces) -> list[dict]:
    """RMSE (in F0, and in the recording's unit) and R² of each experiment over its used samples."""
    out = []
    for e, f in zip(fit.experiments, forces, strict=True):
        used = e.used
        measured, model = e.force[used], f[used]
        error = model - measured
        scale = fit.force_scale[e.name]
        total = float(np.sum((measured - measured.mean()) ** 2))
        out.append(
            {
                "name": e.name,
                "kind": e.kind,
                "target": e.target,
                "data": str(e.data_path),
                "data_sha256": e.data_sha256,
                "samples": int(used.sum()),
                "rmse_f0": float(np.sqrt(np.mean(error**2)) / scale),
                "rmse": float(np.sqrt(np.mean(error**2))),
                "unit": e.force_unit,
                "f0_n": scale if e.kind == "muscle" else None,
                "r2": float(1.0 - np.sum(error**2) / total) if total > 0 else math.nan,
            }
        )
    return out


def _atomic_bytes(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _json(data) -> str:
    def clean(v):
        if isinstance(v, float):
            return v if math.isfinite(v) else None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        if isinstance(v, np.ndarray):
            return clean(v.tolist())
        if isinstance(v, np.floating | np.integer):
            return clean(v.item())
        return v

    return json.dumps(clean(data), indent=2, ensure_ascii=False) + "\n"


class FitOutput:
    """The output folder of one fit."""

    def __init__(self, folder, fit) -> None:

        self.folder = Path(folder)
        self.fit = fit
        self._last_best = -math.inf
        if self.folder.exists() and not self.folder.is_dir():
            raise FitError(f"the output {self.folder} is a file, not a folder")
        for name in ("results.json", "best.json", "report.md"):
            if (self.folder / name).exists():
                raise FitError(
                    f"{self.folder} already holds a fit ({name}); choose another output folder "
                    "(nothing was changed)"
                )
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FitError(f"cannot create the output folder {self.folder}: {exc.strerror or exc}") from None

    def write_best(self, x: np.ndarray, cost: float, force: bool = False) -> None:
        """best.json: the best point so far (throttled to one write per BEST_INTERVAL_S)."""
        t = time.monotonic()
        if not force and t - self._last_best < BEST_INTERVAL_S:
            self._pending = (x.copy(), cost)
            return
        self._last_best = t
        self._pending = None
        data = {
            "updated_utc": now(),
            "cost": cost,
            "parameters": {p.name: float(v) for p, v in zip(self.fit.parameters, x, strict=True)},
        }
        atomic_write_text(self.folder / "best.json", _json(data))

    def write_all(self, result, started_utc: str) -> list[str]:
        """Write every output of ``result``; returns one line per file group written."""
        fit = self.fit
        names = result.names
        stats = result.statistics
        finished = now()
        self.write_best(result.estimate, result.cost, force=True)
        rows = io.StringIO()
        w = csv.writer(rows, lineterminator="\n")
        w.writerow(
            [
                "parameter",
                "unit",
                "start",
                "lower",
                "upper",
                "estimate",
                "standard_error",
                "ci95_low",
                "ci95_high",
                "identifiable",
            ]
        )
        for j, p in enumerate(fit.parameters):
            se = stats["standard_error"][j] if stats else math.nan
            lo = stats["ci95_low"][j] if stats else math.nan
            hi = stats["ci95_high"][j] if stats else math.nan
            ok = "" if stats is None else ("no" if p.name in stats["unidentifiable"] else "yes")
            w.writerow(
                [
                    p.name,
                    p.unit,
                    repr(p.start),
                    repr(p.lower),
                    repr(p.upper),
                    repr(float(result.estimate[j])),
                    repr(se),
                    repr(lo),
                    repr(hi),
                    ok,
                ]
            )
        atomic_write_text(self.folder / "estimates.csv", rows.getvalue())
        if stats is not None:
            rows = io.StringIO()
            w = csv.writer(rows, lineterminator="\n")
            w.writerow(["parameter", *names])
            for name, row in zip(names, stats["correlation"], strict=True):
                w.writerow([name, *(repr(float(v)) for v in row)])
            atomic_write_text(self.folder / "correlation.csv", rows.getvalue())
        plots = [self._plot(e, f) for e, f in zip(fit.experiments, result.forces, strict=True)]
        databases = self._databases(result, finished)
        data = {
            "format": "vm-studio-fit-results",
            "version": 1,
            "status": result.status,
            "message": result.message,
            "fit_file": str(fit.path) if fit.path else None,
            "fit_file_sha256": fit.sha256,
            "fiber_database": str(fit.fiber_db_path) if fit.fiber_db_path else None,
            "muscle_database": str(fit.muscle_db_path) if fit.muscle_db_path else None,
            "started_utc": started_utc,
            "finished_utc": finished,
            "vm_studio_version": _version(),
            "evaluations": result.evaluations,
            "cost": result.cost,
            "n_residuals": result.n_residuals,
            "parameters": [
                {
                    "name": p.name,
                    "unit": p.unit,
                    "start": p.start,
                    "lower": p.lower,
                    "upper": p.upper,
                    "estimate": float(result.estimate[j]),
                    "standard_error": stats["standard_error"][j] if stats else None,
                    "ci95": [stats["ci95_low"][j], stats["ci95_high"][j]] if stats else None,
                    "at_bound": bool(result.estimate[j] <= p.lower or result.estimate[j] >= p.upper),
                }
                for j, p in enumerate(fit.parameters)
            ],
            "statistics": stats,
            "experiments": result.experiments,
            "starts": result.starts,
            "plots": plots,
            "databases": databases,
        }
        atomic_write_text(self.folder / "results.json", _json(data))
        atomic_write_text(self.folder / "report.md", self._report(result, data))
        return [
            f"{self.folder}: results.json, report.md, estimates.csv" + (", correlation.csv" if stats else ""),
            f"{self.folder}: plots " + ", ".join(f"{p}.png/.svg" for p in plots),
            f"{self.folder}: fitted databases " + ", ".join(databases),
        ]

    # ------------------------------------------------------------------ plots
    def _plot(self, e, force) -> str:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        stem = f"fit_{e.name}"
        fig = Figure(figsize=(7.0, 5.0))
        FigureCanvasAgg(fig)
        top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
        t = e.columns["time_s"]
        unit = e.force_unit
        top.plot(t, e.force, ".", ms=2.5, color="0.45", label="measured")
        top.plot(t, force, "-", lw=1.4, color="C0", label="fitted")
        if e.time_window_s is not None:
            for edge in e.time_window_s:
                top.axvline(edge, color="0.7", lw=0.8, ls="--")
        top.set_ylabel(f"force ({unit})")
        top.set_title(f"{e.name}: {'fibre type' if e.kind == 'fiber' else 'muscle'} {e.target}")
        top.legend(loc="best", frameon=False)
        residual = np.where(e.used, force - e.force, np.nan)
        bottom.axhline(0.0, color="0.6", lw=0.8)
        bottom.plot(t, residual, ".", ms=2.5, color="C3")
        bottom.set_xlabel("time (s)")
        bottom.set_ylabel(f"residual ({unit})")
        fig.tight_layout()
        for ext in ("png", "svg"):
            _atomic_bytes(
                self.folder / f"{stem}.{ext}", lambda h, ext=ext: fig.savefig(h, format=ext, dpi=130)
            )
        return stem

    # ------------------------------------------------------------------ fitted databases
    def _databases(self, result, finished: str) -> list[str]:
        from vm_studio.model.storage import save_fiber_db, save_muscle_db
        from vm_studio.study.fit_model import apply_fit_values

        fit = self.fit
        if fit.muscle_db is not None:
            muscle_db = fit.muscle_db.copy(deep_fiber_db=True)
            fiber_db = muscle_db.fiber_db
        else:
            muscle_db, fiber_db = None, fit.fiber_db.copy()
        apply_fit_values(fiber_db, muscle_db, fit.parameters, result.estimate, fit.muscles)
        stats = result.statistics
        lines = []
        for j, p in enumerate(fit.parameters):
            value = float(result.estimate[j])
            if stats is not None and math.isfinite(stats["standard_error"][j]):
                lo, hi = stats["ci95_low"][j], stats["ci95_high"][j]
                lines.append(
                    f"{p.name} = {value:.6g} ± {stats['standard_error'][j]:.3g} "
                    f"(95 % CI {lo:.6g} .. {hi:.6g})"
                )
            else:
                lines.append(f"{p.name} = {value:.6g} (no interval)")
        files = "; ".join(f"{Path(x['data']).name} (sha256 {x['data_sha256']})" for x in result.experiments)
        fits = "; ".join(
            f"{x['name']} RMSE {x['rmse_f0']:.3g} F0, R² {x['r2']:.4f}" for x in result.experiments
        )
        record = (
            f"Fitted by vm-studio fit on {finished} ({result.status}) to {files}. "
            + "; ".join(lines)
            + f". Residuals: {fits}."
        )
        touched_types = {p.tied[1] for p in fit.parameters if p.tied[:1] == ("scaled",)} | {
            p.varied.target[1]
            for p in fit.parameters
            if p.varied is not None and p.varied.target[0] == "fiber_type"
        }
        for index, ft in enumerate(fiber_db.types):
            if ft.name in touched_types:
                old = str(ft.values.get("comments", "") or "")
                fiber_db.set_type_value(index, "comments", (old + " " if old else "") + record)
        old = str(fiber_db.globals.get("comments", "") or "")
        fiber_db.globals["comments"] = (old + "\n" if old else "") + record
        written = []
        save_fiber_db(fiber_db, self.folder / FIBER_COPY)
        written.append(FIBER_COPY)
        if muscle_db is not None:
            for m in muscle_db.muscles:
                if m.name in fit.muscles and any(
                    p.tied == ("pcsa",)
                    or (p.varied is not None and p.varied.target[0] in ("muscle", "composition"))
                    for p in fit.parameters
                ):
                    old = str(m.comments or "")
                    m.comments = (old + " " if old else "") + record
            muscle_db.comments = (str(muscle_db.comments) + "\n" if muscle_db.comments else "") + record
            save_muscle_db(muscle_db, self.folder / MUSCLE_COPY)
            written.append(MUSCLE_COPY)
        return written

    # ------------------------------------------------------------------ report
    def _report(self, result, data) -> str:
        fit = self.fit
        stats = result.statistics
        out = [f"# Fit report: {Path(str(fit.path)).name if fit.path else 'fit'}", ""]
        out.append(f"- Status: **{result.status}**" + (f" ({result.message})" if result.message else ""))
        out.append(f"- Fit file: `{fit.path}` (sha256 `{fit.sha256}`)")
        if fit.fiber_db_path:
            out.append(f"- Fibre-type database: `{fit.fiber_db_path}`")
        if fit.muscle_db_path:
            out.append(f"- Muscle database: `{fit.muscle_db_path}`")
        out.append(
            f"- Started {data['started_utc']}, finished {data['finished_utc']}; "
            f"{result.evaluations} model evaluations"
        )
        out.append(
            f"- Cost ½ Σ r² = {_fmt(result.cost)} over {result.n_residuals} residuals, "
            f"{len(result.names)} parameters"
        )
        out.append("")
        out.append("## Estimates")
        out.append("")
        out.append("| parameter | unit | start | estimate | standard error | 95 % interval | bounds |")
        out.append("|---|---|---|---|---|---|---|")
        for j, p in enumerate(fit.parameters):
            est = float(result.estimate[j])
            if stats:
                se = _fmt(stats["standard_error"][j], 3)
                ci = f"{_fmt(stats['ci95_low'][j])} .. {_fmt(stats['ci95_high'][j])}"
            else:
                se, ci = "n/a", "n/a"
            bound = " (at its bound)" if est <= p.lower or est >= p.upper else ""
            out.append(
                f"| `{p.name}` | {p.unit} | {_fmt(p.start)} | {_fmt(est)}{bound} | {se} | {ci} | "
                f"[{_fmt(p.lower)}, {_fmt(p.upper)}] |"
            )
        out.append("")
        if any(float(result.estimate[j]) in (p.lower, p.upper) for j, p in enumerate(fit.parameters)):
            out.append(
                "An estimate at its bound is where the bounds stopped the fit, not where the data put it: "
                "its interval is not meaningful. Widen the bound if it is not a physical limit."
            )
            out.append("")
        if stats is None:
            out.append(
                "No intervals: the Jacobian at the best point is not available (the fit did not finish)."
            )
        else:
            out.append(
                f"Intervals: estimate ± t(0.975, {stats['degrees_of_freedom']}) × standard error, from the "
                f"covariance s² (JᵀJ)⁻¹ at the optimum (s² = {_fmt(stats['residual_variance'], 4)}); "
                "condition number of the "
                f"column-normalised Jacobian {_fmt(stats['condition_number'], 3)}."
            )
            out.append("")
            if stats["unidentifiable"]:
                out.append(
                    "**Warning: the data cannot identify** "
                    + ", ".join(
                        f"`{n}` ({stats['unidentifiable_reason'][n]})" for n in stats["unidentifiable"]
                    )
                    + ". Fix some of them, or add experiments that separate them."
                )
                out.append("")
            for direction in stats["undetermined_directions"]:
                if len(direction) > 1:
                    terms = " + ".join(f"{w:.3g} `{n}`" for n, w in direction.items())
                    out.append(f"- undetermined combination (column-normalised): {terms}")
            for a, b, c in stats["strongly_correlated"]:
                out.append(f"- `{a}` and `{b}` are strongly correlated (r = {c:.4f})")
            if stats["strongly_correlated"] or any(len(d) > 1 for d in stats["undetermined_directions"]):
                out.append("")
            out.append("### Correlation matrix")
            out.append("")
            out.append("| | " + " | ".join(f"`{n}`" for n in result.names) + " |")
            out.append("|---" * (len(result.names) + 1) + "|")
            for name, row in zip(result.names, stats["correlation"], strict=True):
                out.append(f"| `{name}` | " + " | ".join(_fmt(v, 3) for v in row) + " |")
            out.append("")
        out.append("## Experiments")
        out.append("")
        out.append("| experiment | kind | target | samples | RMSE (F0) | RMSE | R² | data (sha256) |")
        out.append("|---|---|---|---|---|---|---|---|")
        for x in result.experiments:
            out.append(
                f"| {x['name']} | {x['kind']} | {x['target']} | {x['samples']} | {_fmt(x['rmse_f0'], 3)} | "
                f"{_fmt(x['rmse'], 3)} {x['unit']} | {_fmt(x['r2'], 4)} | `{Path(x['data']).name}` "
                f"(`{x['data_sha256'][:16]}…`) |"
            )
        out.append("")
        for stem in data["plots"]:
            out.append(f"![{stem}]({stem}.png)")
            out.append("")
        if result.starts:
            out.append("## Starts")
            out.append("")
            out.append("| start | from | cost | status |")
            out.append("|---|---|---|---|")
            for s in result.starts:
                x0 = ", ".join(_fmt(v, 4) for v in s["x0"])
                out.append(
                    f"| {s['start']} | {x0} | {_fmt(s['cost']) if s['cost'] is not None else 'n/a'} "
                    f"| {s['status']} |"
                )
            out.append("")
        out.append("## Files")
        out.append("")
        out.append("- `results.json`: everything above, machine-readable; `estimates.csv`, `correlation.csv`")
        out.append(
            "- "
            + ", ".join(f"`{d}`" for d in data["databases"])
            + ": the databases with the fitted values (comments record the fit)"
        )
        out.append("- `fit_<experiment>.png` / `.svg`: measured and fitted force, residuals")
        out.append("")
        return "\n".join(out)


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("vm-studio")
    except Exception:
        return "unknown"
