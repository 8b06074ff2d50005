"""Shared fixtures of the study tests: one real Dask LocalCluster (2 single-threaded worker processes)
for the whole session, and a writer of small study files next to a copy of nothing (the shipped
databases are named by absolute path)."""

from __future__ import annotations

import logging
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HUMAN_ARM = REPO / "databases" / "human_arm.yaml"


@pytest.fixture(scope="session")
def dask_cluster():
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, silence_logs=logging.ERROR, dashboard_address=":0"
    )
    yield cluster
    cluster.close()


@pytest.fixture(scope="session")
def dask_client(dask_cluster):
    from dask.distributed import Client

    client = Client(dask_cluster, set_as_default=False)
    yield client
    client.close()


BASE_STUDY = f"""\
format: vm-studio-study
version: 1
muscle_database: {HUMAN_ARM.as_posix()}
muscles: [biceps_long]
duration_s: 0.3
dt_s: 0.001
inputs:
  activation: {{shape: step, time_s: 0.05, before: 0.0, after: 1.0}}
  path_length_m: 0.39
"""


def write_study(folder: Path, body: str, name: str = "study.yaml", header: str = BASE_STUDY) -> Path:
    """A study file ``folder/name``: the base header (muscle database, muscles, duration, inputs) + body."""
    path = Path(folder) / name
    path.write_text(header + body, encoding="utf-8")
    return path
