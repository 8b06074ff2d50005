"""The output folder of a study (docs/studies.md "Outputs").

::

    DIR/manifest.json          study file hash, VM Studio version, core hash, dates, progress
    DIR/chunks/summary-NNNNNN.parquet   one file per finished chunk (written atomically)
    DIR/summary.parquet        every finished chunk's rows in variant order (rewritten at the end)
    DIR/traces.zarr            decimated traces [row, time] per signal, when the study asks for them

A chunk counts as finished when its summary file exists: its traces are written before it, and each file
is written under a temporary name and renamed, so a killed study leaves only whole chunks and
``resume`` runs exactly the missing ones. Memory stays bounded: one chunk's results at a time.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import os
import platform
from pathlib import Path

import numpy as np

from vm_studio.study.chunk import DERIVED, ChunkResult
from vm_studio.study.metrics import METRIC_UNITS, METRICS

__all__ = ["MANIFEST_FORMAT", "StudyError", "StudyOutput", "core_sha256"]

MANIFEST_FORMAT = "vm-studio-study-output"
TRACE_UNITS = {
    "force_n": "N",
    "force_f0": "F0",
    "fascicle_length_l0": "L0",
    "fascicle_velocity_l0_per_s": "L0/s",
    "activation": "",
    "path_length_m": "m",
    "stimulus_pps": "pulses/s",
}
#: Largest zarr chunk of traces, in samples (about 32 MB of float64).
_MAX_TRACE_CHUNK_SAMPLES = 4_000_000


class StudyError(ValueError):
    """An expected failure of a study (output folder, cluster, resume): one line for the user."""


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def core_sha256() -> str | None:
    """SHA-256 of the numerical core's source files (every .py under vm_studio/core, by relative path),
    or None when they cannot be read."""
    try:
        import vm_studio.core as core

        folder = Path(core.__file__).parent
        digest = hashlib.sha256()
        for path in sorted(folder.rglob("*.py"), key=lambda p: p.relative_to(folder).as_posix()):
            digest.update(path.relative_to(folder).as_posix().encode())
            digest.update(path.read_bytes())
        return digest.hexdigest()
    except OSError:
        return None


def _atomic_bytes(path: Path, write) -> None:
    partial = path.with_name(f".{path.name}.partial")
    try:
        write(partial)
        os.replace(partial, path)
    except BaseException:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise


class StudyOutput:
    """The output folder of one study, created fresh or reopened for ``resume``.

    Raises
    ------
    StudyError
        When the folder already holds a study and ``resume`` is off, or holds another study (a different
        study file, database, chunking or design) and ``resume`` is on.
    """

    def __init__(self, folder, study, payload, n_variants: int, resume: bool = False) -> None:
        import pyarrow as pa

        self.folder = Path(folder)
        self.study = study
        self.payload = payload
        self.n_variants = n_variants
        self.n_muscles = len(study.muscles)
        self.chunk_size = study.chunk_size
        self.n_chunks = -(-n_variants // self.chunk_size)
        self.manifest_path = self.folder / "manifest.json"
        self.chunk_folder = self.folder / "chunks"
        self.summary_path = self.folder / "summary.parquet"
        self.traces_path = self.folder / "traces.zarr"
        kinds = {"float": pa.float64(), "int": pa.int64(), "str": pa.string()}
        fields = [("variant_id", pa.int64()), ("muscle", pa.string())]
        fields += [(p.name, kinds[p.kind]) for p in study.parameters]
        fields += [(k, pa.float64()) for k in DERIVED]
        fields += [("scheme", pa.string())]
        fields += [(k, pa.float64()) for k in METRICS]
        fields += [("status", pa.string()), ("message", pa.string())]
        self.schema = pa.schema(fields)
        if self.folder.exists() and not self.folder.is_dir():
            raise StudyError(f"the output {self.folder} exists and is not a folder")
        if resume:
            self._reopen()
        else:
            self._create()

    # ------------------------------------------------------------------ manifest
    def _identity(self) -> dict:
        return {
            "study_sha256": self.study.sha256,
            "database_sha256": self.payload.key,
            "n_variants": self.n_variants,
            "n_muscles": self.n_muscles,
            "chunk_size": self.chunk_size,
        }

    def _create(self) -> None:
        if self.manifest_path.exists() or self.chunk_folder.exists():
            raise StudyError(
                f"{self.folder} already holds a study (manifest.json): continue it with --resume "
                "(resume=True) or choose another output folder"
            )
        try:
            self.chunk_folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StudyError(
                f"cannot create the output folder {self.folder}: {exc.strerror or exc}"
            ) from None
        import dask
        import distributed

        import vm_studio
        from vm_studio.core import HAVE_NUMBA

        now = _now()
        self.manifest = {
            "format": MANIFEST_FORMAT,
            "version": 1,
            "study_file": str(self.study.path) if self.study.path else None,
            "muscle_database": str(self.study.muscle_db_path),
            **self._identity(),
            "n_chunks": self.n_chunks,
            "chunks_done": 0,
            "status": "running",
            "muscles": list(self.study.muscles),
            "parameters": [p.name for p in self.study.parameters],
            "design": self.study.design.type,
            "metrics": {k: METRIC_UNITS[k] for k in METRICS},
            "traces": None
            if self.study.traces is None
            else {"decimate": self.study.traces.decimate, "signals": list(self.study.traces.signals)},
            "vm_studio_version": vm_studio.__version__,
            "core_sha256": core_sha256(),
            "numba": bool(HAVE_NUMBA),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "dask": dask.__version__,
            "distributed": distributed.__version__,
            "scheduler": None,
            "created_utc": now,
            "updated_utc": now,
            "finished_utc": None,
        }
        self.write_manifest()
        if self.study.traces is not None:
            self._create_traces()

    def _reopen(self) -> None:
        if not self.manifest_path.is_file():
            raise StudyError(f"nothing to resume in {self.folder}: it has no manifest.json")
        try:
            manifest = json.loads(self.manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise StudyError(f"cannot read {self.manifest_path}: {exc}") from None
        if not isinstance(manifest, dict) or manifest.get("format") != MANIFEST_FORMAT:
            raise StudyError(f"{self.manifest_path} is not the manifest of a VM Studio study")
        labels = {
            "study_sha256": "the study file",
            "database_sha256": "the muscle or fibre-type database",
            "n_variants": "the number of variants",
            "n_muscles": "the muscles",
            "chunk_size": "chunk_size",
        }
        for key, value in self._identity().items():
            if manifest.get(key) != value:
                raise StudyError(
                    f"cannot resume {self.folder}: {labels[key]} changed since the study was started "
                    "(run it into a new output folder)"
                )
        core = core_sha256()
        if manifest.get("core_sha256") and core and manifest["core_sha256"] != core:
            raise StudyError(
                f"cannot resume {self.folder}: the numerical core changed since the study was started "
                "(core_sha256 of manifest.json), so its chunks would not be the bits of one run: run it into "
                "a new output folder"
            )
        self.manifest = manifest
        self.chunk_folder.mkdir(exist_ok=True)
        if self.study.traces is not None and not self.traces_path.exists():
            self._create_traces()

    def write_manifest(self, **changes) -> None:
        self.manifest.update(changes)
        self.manifest["updated_utc"] = _now()
        text = json.dumps(self.manifest, indent=2) + "\n"
        _atomic_bytes(self.manifest_path, lambda p: p.write_text(text, encoding="utf-8"))

    # ------------------------------------------------------------------ chunks
    def chunk_path(self, chunk: int) -> Path:
        return self.chunk_folder / f"summary-{chunk:06d}.parquet"

    def done_chunks(self) -> set[int]:
        """Chunks whose summary file exists (finished)."""
        done = set()
        for path in self.chunk_folder.glob("summary-*.parquet"):
            with contextlib.suppress(ValueError):
                done.add(int(path.stem.split("-")[1]))
        return {c for c in done if 0 <= c < self.n_chunks}

    def write_chunk(self, result: ChunkResult) -> None:
        """Store one finished chunk: traces first, then its summary file (atomically)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        if result.traces is not None and self.study.traces is not None:
            import zarr

            group = zarr.open_group(str(self.traces_path), mode="r+")
            first = result.chunk * self.chunk_size * self.n_muscles
            for signal, array in result.traces.items():
                group[signal][first : first + array.shape[0], :] = array
        table = pa.Table.from_pydict(result.columns, schema=self.schema)
        _atomic_bytes(self.chunk_path(result.chunk), lambda p: pq.write_table(table, p))

    def write_summary(self) -> int:
        """Write ``summary.parquet`` from the finished chunks in variant order, one chunk in memory at a
        time; returns the number of rows."""
        import pyarrow.parquet as pq

        rows = 0

        def write(path: Path) -> None:
            nonlocal rows
            with pq.ParquetWriter(path, self.schema) as writer:
                for chunk in sorted(self.done_chunks()):
                    table = pq.read_table(self.chunk_path(chunk), schema=self.schema)
                    writer.write_table(table)
                    rows += table.num_rows

        _atomic_bytes(self.summary_path, write)
        return rows

    def read_summary(self):
        """``summary.parquet`` as a pandas DataFrame."""
        import pandas as pd

        return pd.read_parquet(self.summary_path)

    # ------------------------------------------------------------------ traces
    def _create_traces(self) -> None:
        import zarr

        from vm_studio.core.signals import time_grid

        traces = self.study.traces
        t = time_grid(self.study.duration_s, self.study.dt_s)[:: traces.decimate]
        n_rows = self.n_variants * self.n_muscles
        rows_per_chunk = self.chunk_size * self.n_muscles
        time_chunk = int(max(1, min(t.shape[0], _MAX_TRACE_CHUNK_SAMPLES // rows_per_chunk)))
        group = zarr.open_group(str(self.traces_path), mode="w")
        group.attrs.update(
            {
                "muscles": list(self.study.muscles),
                "decimate": traces.decimate,
                "units": {s: TRACE_UNITS[s] for s in traces.signals},
                "rows": "row = variant_id * len(muscles) + muscle index; NaN where a variant did not run",
            }
        )
        time_array = group.create_array("time_s", shape=t.shape, dtype="float64", chunks=(t.shape[0],))
        time_array[:] = t
        ids = np.arange(n_rows, dtype=np.int64)
        for name, values in (("variant_id", ids // self.n_muscles), ("muscle_index", ids % self.n_muscles)):
            array = group.create_array(name, shape=(n_rows,), dtype="int64", chunks=(rows_per_chunk,))
            array[:] = values
        for signal in traces.signals:
            group.create_array(
                signal,
                shape=(n_rows, t.shape[0]),
                dtype="float64",
                chunks=(rows_per_chunk, time_chunk),
                fill_value=np.nan,
                attributes={"unit": TRACE_UNITS[signal]},
            )
