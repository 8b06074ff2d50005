"""Studies: many variants of muscles and fibre types run in parallel on Dask (docs/studies.md).

Qt-free. A study file (:func:`load_study`) names a muscle database, the muscles, the inputs, the
parameters to vary and a design; :func:`run_study` builds every variant as a database (or reports it
invalid with its validation message), runs chunks of variants as one :class:`~vm_studio.core.MuscleBatch`
per Dask task, and writes ``summary.parquet`` (one row per variant and muscle), optional ``traces.zarr``
and ``manifest.json``; :mod:`vm_studio.study.sensitivity` computes Sobol or Morris indices.
"""

from vm_studio.study.metrics import METRIC_UNITS, METRICS, trace_metrics
from vm_studio.study.output import StudyError
from vm_studio.study.runner import StudyProgress, run_study
from vm_studio.study.studyfile import Study, load_study, loads_study
from vm_studio.study.variants import variant_database

__all__ = [
    "METRICS",
    "METRIC_UNITS",
    "Study",
    "StudyError",
    "StudyProgress",
    "load_study",
    "loads_study",
    "run_study",
    "trace_metrics",
    "variant_database",
]

# Fitting parameters to recordings (docs/fitting.md).
from vm_studio.study.fit import FitError, FitProgress, FitResult, fit_to_data
from vm_studio.study.fitfile import Fit, load_fit, loads_fit

__all__ += ["Fit", "FitError", "FitProgress", "FitResult", "fit_to_data", "load_fit", "loads_fit"]
