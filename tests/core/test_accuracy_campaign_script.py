"""benchmarks/accuracy_campaign.py end to end on two small cases: rows, summary, resume, report."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
import accuracy_campaign as ac

CASES = "m0000-slack_builtin-2ms,m0001-isometric_step-1ms"


def _rows(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_campaign_runs_resumes_and_reports(tmp_path):
    out = tmp_path / "campaign.csv"
    args = ["--muscles", "1", "--seed", "1", "--schemes", "auto,ros2", "--cases", CASES, "--out", str(out)]
    assert ac.main(args) == 0
    rows = _rows(out)
    assert sorted((r["case_id"], r["scheme"]) for r in rows) == sorted(
        (c, s) for c in CASES.split(",") for s in ("auto", "ros2")
    )
    for r in rows:
        assert r["status"] == "ok"
        assert r["ref_kind"] == "radau"
        assert float(r["ref_wall_s"]) >= 0.0
        assert np.isfinite(float(r["max_df_f0"]))
    auto = {r["case_id"]: r for r in rows if r["scheme"] == "auto"}
    for r in auto.values():  # the default within the campaign's limits on these two cases
        assert float(r["max_df_f0"]) <= ac.LIMIT_FORCE_F0
        assert float(r["max_dv_l0_per_s"]) <= ac.LIMIT_VELOCITY_L0_PER_S
    # the built-in slack case is where ros2 is not accurate: the campaign must see it
    ros2 = {r["case_id"]: r for r in rows if r["scheme"] == "ros2"}
    assert float(ros2["m0000-slack_builtin-2ms"]["max_df_f0"]) > ac.LIMIT_FORCE_F0
    assert ac.summary_path(out).exists()
    assert len(list((tmp_path / "refs").glob("*.npz"))) == 2  # one cached reference per case

    # resume: nothing left to run, nothing appended
    assert ac.main([*args, "--resume"]) == 0
    assert len(_rows(out)) == len(rows)

    # the summary per scheme: the default over no limit, ros2 over on the slack case
    ac.summary_path(out).unlink()
    assert ac.main(["--out", str(out), "--report-only"]) == 0
    summary = {r["scheme"]: r for r in _rows(ac.summary_path(out))}
    assert summary["auto"]["n"] == summary["ros2"]["n"] == "2"
    assert summary["auto"]["over_any"] == "0"
    assert summary["ros2"]["over_any"] == "1"
    assert float(summary["ros2"]["max_df_f0_max"]) == float(ros2["m0000-slack_builtin-2ms"]["max_df_f0"])
