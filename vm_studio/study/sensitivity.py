"""Sensitivity analysis of study metrics (docs/studies.md "Sensitivity").

- Sobol first-order (S1) and total (ST) indices with bootstrap confidence intervals (SALib, Saltelli's
  estimators), from the ``saltelli`` design;
- Morris elementary effects (mu, mu*, sigma; SALib) from the ``morris`` design. Effects are per unit of
  the normalised parameter range: mu* is the mean absolute change of the metric (in its unit) when a
  parameter moves across its whole range (lower to upper).

The indices are computed on the design's points in the unit hypercube, mapped onto the parameters as the
study did (linear, log or discrete), so they describe the parameters over the ranges the study file
gives. Every variant must have run: a metric with invalid or failed variants (or NaN values, e.g. a rise
time of a force that never rises) is reported and left out.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from vm_studio.study.design import unit_problem
from vm_studio.study.metrics import METRIC_UNITS

__all__ = ["morris_indices", "plot_indices", "sobol_indices", "write_sensitivity"]


def _problem(names) -> dict:
    problem = unit_problem(len(names))
    problem["names"] = list(names)
    return problem


def sobol_indices(y, names, second_order: bool = False, seed: int = 0):
    """Sobol S1 and ST (with 95 % confidence half-widths) of the outputs ``y`` of a Saltelli design
    (:func:`vm_studio.study.design.unit_points`, design type ``saltelli``) over the parameters ``names``;
    a pandas DataFrame with one row per parameter."""
    import pandas as pd
    from SALib.analyze import sobol

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = sobol.analyze(
            _problem(names), np.asarray(y, dtype=np.float64), calc_second_order=second_order, seed=seed
        )
    return pd.DataFrame(
        {
            "parameter": list(names),
            "S1": result["S1"],
            "S1_conf": result["S1_conf"],
            "ST": result["ST"],
            "ST_conf": result["ST_conf"],
        }
    )


def morris_indices(points, y, names, levels: int = 4, seed: int = 0):
    """Morris mu, mu*, sigma and the confidence half-width of mu* of the outputs ``y`` at the Morris
    design's unit points ``points``; a pandas DataFrame with one row per parameter."""
    import pandas as pd
    from SALib.analyze import morris

    result = morris.analyze(
        _problem(names),
        np.asarray(points, dtype=np.float64),
        np.asarray(y, dtype=np.float64),
        num_levels=levels,
        seed=seed,
    )
    return pd.DataFrame(
        {
            "parameter": list(names),
            "mu": np.asarray(result["mu"], dtype=np.float64),
            "mu_star": np.asarray(result["mu_star"], dtype=np.float64),
            "sigma": np.asarray(result["sigma"], dtype=np.float64),
            "mu_star_conf": np.asarray(result["mu_star_conf"], dtype=np.float64),
        }
    )


def plot_indices(table, method: str, metric: str, title: str, stem: Path) -> list[Path]:
    """Bar plot of one metric's indices as ``stem``.png and ``stem``.svg (matplotlib, which comes with
    SALib; drawn without pyplot's global state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    names = list(table["parameter"])
    x = np.arange(len(names))
    figure = Figure(figsize=(max(5.0, 1.0 + 1.1 * len(names)), 4.5), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    if method == "sobol":
        width = 0.38
        axes.bar(x - width / 2, table["S1"], width, yerr=table["S1_conf"], capsize=3, label="first order S1")
        axes.bar(x + width / 2, table["ST"], width, yerr=table["ST_conf"], capsize=3, label="total ST")
        axes.set_ylabel("Sobol index (dimensionless)")
        axes.axhline(0.0, color="black", linewidth=0.6)
        axes.legend()
    else:
        unit = METRIC_UNITS.get(metric, "")
        axes.bar(x, table["mu_star"], 0.6, yerr=table["mu_star_conf"], capsize=3, label="μ*")
        axes.plot(x, table["sigma"], "o", color="black", label="σ")
        axes.set_ylabel(f"μ*, σ of {metric} ({unit} per range)")
        axes.legend()
    axes.set_xticks(x, names, rotation=20, ha="right")
    axes.set_xlabel("parameter")
    axes.set_title(title)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    figure.savefig(paths[0], dpi=150)
    figure.savefig(paths[1])
    return paths


def write_sensitivity(study, summary, folder) -> list[str]:
    """Compute the indices the study asks for (``sensitivity`` key), write ``sensitivity.csv``,
    ``sensitivity.parquet`` and one bar plot per muscle and metric (PNG and SVG) into ``folder``;
    returns one-line messages (what was written, which metrics were left out and why)."""
    import pandas as pd

    spec = study.sensitivity
    folder = Path(folder)
    names = [p.name for p in study.parameters]
    _, points = study.variant_rows()
    messages: list[str] = []
    tables = []
    for muscle in study.muscles:
        rows = summary[summary["muscle"] == muscle].sort_values("variant_id")
        for metric in spec.metrics:
            y = rows[metric].to_numpy(dtype=np.float64)
            bad = int(np.count_nonzero(~np.isfinite(y)))
            if len(y) != study.n_variants or bad:
                missing = bad or study.n_variants - len(y)
                messages.append(
                    f"sensitivity of {metric} ({muscle}) left out: {missing} variants have no value "
                    "(invalid, failed or NaN); every variant of the design must run"
                )
                continue
            if spec.method == "sobol":
                table = sobol_indices(y, names, study.design.second_order, study.design.seed)
            else:
                table = morris_indices(points, y, names, study.design.levels, study.design.seed)
            table.insert(0, "metric", metric)
            table.insert(0, "muscle", muscle)
            tables.append(table)
            stem = folder / f"sensitivity_{re.sub(r'[^A-Za-z0-9_.-]', '_', muscle)}_{metric}"
            title = f"{'Sobol' if spec.method == 'sobol' else 'Morris'} sensitivity of {metric} ({muscle})"
            plot_indices(table, spec.method, metric, title, stem)
    if tables:
        result = pd.concat(tables, ignore_index=True)
        result.to_csv(folder / "sensitivity.csv", index=False)
        result.to_parquet(folder / "sensitivity.parquet", index=False)
        messages.append(f"sensitivity indices ({spec.method}): {folder / 'sensitivity.csv'} and bar plots")
    return messages
