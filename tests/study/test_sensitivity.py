"""Sensitivity analysis: the Sobol indices of the Ishigami function from the study's own Saltelli design
and mapping match the analytic values; a Saltelli study of a muscle writes the table and the plots; a
Morris design gives elementary effects."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from vm_studio.study import load_study, run_study
from vm_studio.study.design import Design, design_rows
from vm_studio.study.parameters import VariedParameter
from vm_studio.study.sensitivity import morris_indices, sobol_indices

from .conftest import write_study

# Ishigami & Homma (1990), a = 7, b = 0.1, inputs uniform on [-pi, pi]: analytic first-order and total
# indices (Saltelli et al. 2008, Global Sensitivity Analysis, section 4.8)
A, B = 7.0, 0.1
VARIANCE = A**2 / 8 + B * math.pi**4 / 5 + B**2 * math.pi**8 / 18 + 0.5
V1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
V2 = A**2 / 8
V13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
S1 = (V1 / VARIANCE, V2 / VARIANCE, 0.0)
ST = ((V1 + V13) / VARIANCE, V2 / VARIANCE, V13 / VARIANCE)


def ishigami(x: np.ndarray) -> np.ndarray:
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_analytic_values():
    assert pytest.approx((0.3139, 0.4424, 0.0), abs=1e-4) == S1
    assert pytest.approx((0.5576, 0.4424, 0.2437), abs=1e-4) == ST


def test_sobol_indices_of_the_ishigami_function():
    parameters = [
        VariedParameter(f"x{i}", ("inputs", "activation", "value"), lower=-math.pi, upper=math.pi)
        for i in range(1, 4)
    ]
    rows, _ = design_rows(Design("saltelli", 4096, seed=7), parameters)
    y = ishigami(np.array(rows))
    table = sobol_indices(y, ["x1", "x2", "x3"], seed=7)
    assert table["S1"].to_numpy() == pytest.approx(S1, abs=0.03)
    assert table["ST"].to_numpy() == pytest.approx(ST, abs=0.03)
    assert (table["S1_conf"] < 0.05).all() and (table["ST_conf"] < 0.05).all()


def test_morris_ranks_the_ishigami_inputs():
    parameters = [
        VariedParameter(f"x{i}", ("inputs", "activation", "value"), lower=-math.pi, upper=math.pi)
        for i in range(1, 4)
    ]
    rows, points = design_rows(Design("morris", 200, seed=3, levels=4), parameters)
    table = morris_indices(points, ishigami(np.array(rows)), ["x1", "x2", "x3"], levels=4, seed=3)
    # x3 acts only through its interaction with x1: large sigma relative to mu
    assert (table["mu_star"] > 0).all()
    assert table.loc[2, "sigma"] > abs(table.loc[2, "mu"])


SALTELLI = """\
parameters:
  - {name: composition.S.fraction, lower: 0.2, upper: 0.8, balance: F}
  - {name: fiber_type.F.tf1_ms, lower: 20, upper: 40}
design: {type: saltelli, n: 8, seed: 2}
chunk_size: 16
sensitivity: {metrics: [peak_force_n, rise_time_50_s]}
"""


def test_saltelli_study_writes_indices_and_plots(tmp_path, dask_client):
    study = load_study(write_study(tmp_path, SALTELLI))
    assert study.n_variants == 8 * 4
    messages = []
    summary = run_study(study, tmp_path / "out", client=dask_client, log=messages.append)
    assert (summary["status"] == "ok").all()
    table = pd.read_csv(tmp_path / "out" / "sensitivity.csv")
    assert list(table.columns) == ["muscle", "metric", "parameter", "S1", "S1_conf", "ST", "ST_conf"]
    assert len(table) == 4 and set(table["metric"]) == {"peak_force_n", "rise_time_50_s"}
    assert pd.read_parquet(tmp_path / "out" / "sensitivity.parquet").equals(table)
    for metric in ("peak_force_n", "rise_time_50_s"):
        png = tmp_path / "out" / f"sensitivity_biceps_long_{metric}.png"
        svg = tmp_path / "out" / f"sensitivity_biceps_long_{metric}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        text = svg.read_text()
        assert text.lstrip().startswith("<?xml") and "Sobol index (dimensionless)" in text
    assert any("sensitivity.csv" in m for m in messages)
