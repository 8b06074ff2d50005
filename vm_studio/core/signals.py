"""Input signals, time grid and CSV output of a simulation run (spec 5.1 ports; decisions items 7, 9).

One home for the rules that ``vm-studio simulate``, the exported blocks' command line (``DIR/_vm_cli.py``,
which imports this module from its verbatim core copy ``DIR/_vm_core``), the studies, the run panel and
the OpenSim writers share, so that every door writes byte-identical CSV files for the same inputs (a test
checks this for every example muscle and mode). Standard library and numpy only, like the rest of the
core:

- SPEC (``--activation``, ``--path-length``, ``--stimulus``): a number (constant), or a CSV file whose
  header is ``time_s,value`` (strictly increasing times; linear interpolation, constant beyond the ends).
- Time grid: ``t_k = round(k * dt, 12)`` for ``k = 0 .. floor(duration / dt + 1e-9)``, plus
  ``duration`` itself when it is not on the grid.
- CSV: the header line of ``SimulationResult.CSV_COLUMNS`` (time_s, activation, path_length_m, force_N,
  force_F0, fascicle_length_L0, fascicle_velocity_L0_per_s), then one row per time (row 0 = the initial
  state, decisions item 9); every number written with ``repr`` (exact float64); lines end with ``\\n``.
- Defined input ranges: activation in [0, 1], stimulus in [0, :data:`MAX_STIMULUS_PPS`] pulses/s, path
  length > 0 m; a value outside is refused with :class:`SpecError` naming the option.
"""

from __future__ import annotations

import contextlib
import csv
import math
import os
import sys
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .batch import _SCHEMES
from .batch import INTERPOLATIONS as _BATCH_INTERPOLATIONS
from .block import SimulationResult
from .ranges import STIMULUS_MAX_PPS

if TYPE_CHECKING:
    #: A SPEC read by :func:`read_spec`: a number, or (times_s, values).
    _Spec = float | tuple[NDArray[np.float64], NDArray[np.float64]]

__all__ = [
    "CSV_CHUNK_ROWS",
    "CSV_COLUMNS",
    "CSV_HEADER",
    "INTERPOLATIONS",
    "MAX_OUTPUT_ROWS",
    "MAX_SPEC_BYTES",
    "MAX_STIMULUS_PPS",
    "SCHEMES",
    "BlockLike",
    "SpecError",
    "check_signal_ranges",
    "csv_text",
    "excerpt",
    "linear",
    "output_rows",
    "read_spec",
    "signals_on_grid",
    "simulation_csv_chunks",
    "table_chunks",
    "time_grid",
    "write_chunks",
    "write_csv_output",
]

#: Result attributes written to the CSV, in column order.
CSV_COLUMNS = (
    "time_s",
    "activation",
    "path_length_m",
    "force_n",
    "force_f0",
    "fascicle_length_l0",
    "fascicle_velocity_l0_per_s",
)
#: Header names of those columns (the core's ``SimulationResult.CSV_COLUMNS``: the unit in each name).
CSV_HEADER: tuple[str, ...] = SimulationResult.CSV_COLUMNS


class SpecError(ValueError):
    """A bad command-line input; the message names the option and what was expected."""


MAX_OUTPUT_ROWS = 10_000_000
"""Default limit on the rows of one output CSV (about 1.5 GB of text; ``--max-rows`` raises it)."""
MAX_SPEC_BYTES = 100 * 1024 * 1024
"""A SPEC CSV file larger than this (100 MiB) is refused before it is read."""
CSV_CHUNK_ROWS = 100_000
"""Rows formatted and written at a time (the text of the whole output is never held in memory)."""
MAX_STIMULUS_PPS = STIMULUS_MAX_PPS
"""Highest FES stimulus frequency accepted, pulses/s (a motor axon cannot follow faster trains; the
core's :data:`~.ranges.STIMULUS_MAX_PPS`)."""

#: The --scheme choices: the scheme names of :class:`~.batch.MuscleBatch` ("auto" first, the default).
SCHEMES: tuple[str, ...] = tuple(_SCHEMES)
#: The --interpolation choices: :data:`.batch.INTERPOLATIONS` ("linear" first, the default).
INTERPOLATIONS: tuple[str, ...] = _BATCH_INTERPOLATIONS


class _BlockParams(Protocol):
    @property
    def recruitment_mode(self) -> str: ...


class BlockLike(Protocol):
    """What :func:`simulation_csv_chunks` needs of a block (the core's MuscleBlock, an exported block)."""

    @property
    def params(self) -> _BlockParams: ...

    def simulate(
        self,
        times_s: NDArray[np.float64],
        activation: NDArray[np.float64],
        path_length_m: NDArray[np.float64],
        stimulus_pps: NDArray[np.float64] | None = ...,
        *,
        resume: bool = ...,
        interpolation: str = ...,
    ) -> object: ...


def read_spec(spec: str, what: str) -> _Spec:
    """A SPEC argument: a number, or a CSV file with the header ``time_s,value``.

    Returns a float, or a pair (times_s, values) of float arrays with strictly increasing times.
    Raises :class:`SpecError`.
    """
    try:
        value = float(spec)
    except ValueError:
        pass
    else:
        if not math.isfinite(value):
            raise SpecError(f"{what}: expected a finite number, got {spec!r}")
        return value
    return _read_spec_csv(Path(spec), spec, what)


def _spec_rows(path: Path, spec: str, what: str) -> list[list[str]]:
    """The non-blank rows of the SPEC file ``path`` (a regular file within MAX_SPEC_BYTES)."""
    if not path.is_file():  # False for folders, FIFOs and devices as well
        raise SpecError(f"{what}: {excerpt(spec)} is neither a number nor an existing regular CSV file")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise SpecError(f"{what}: cannot read {path}: {exc.strerror or exc}") from None
    if size > MAX_SPEC_BYTES:
        raise SpecError(
            f"{what}: {path} is {size / 2**20:.0f} MiB, over the {MAX_SPEC_BYTES // 2**20} MiB limit"
        )
    try:
        with path.open(newline="") as handle:
            return [row for row in csv.reader(handle) if row and any(cell.strip() for cell in row)]
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError(f"{what}: cannot read {path}: {exc}") from None
    except csv.Error as exc:  # e.g. a field longer than the csv module's limit
        raise SpecError(f"{what}: {path} is not a readable CSV file ({exc})") from None


def _read_spec_csv(path: Path, spec: str, what: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(times_s, values) of a SPEC CSV file with the header ``time_s,value`` (see :func:`read_spec`)."""
    rows = _spec_rows(path, spec, what)
    if not rows or [c.strip() for c in rows[0]][:2] != ["time_s", "value"]:
        raise SpecError(f"{what}: {path} must start with the header line 'time_s,value'")
    times, values = [], []
    for line_no, row in enumerate(rows[1:], start=2):
        if len(row) < 2:
            raise SpecError(f"{what}: {path} line {line_no}: expected two columns time_s,value")
        try:
            t, v = float(row[0]), float(row[1])
        except ValueError:
            raise SpecError(
                f"{what}: {path} line {line_no}: expected two numbers, got {excerpt(','.join(row))}"
            ) from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise SpecError(f"{what}: {path} line {line_no}: values must be finite")
        times.append(t)
        values.append(v)
    if not times:
        raise SpecError(f"{what}: {path} has no data rows")
    times_arr = np.array(times)
    if np.any(np.diff(times_arr) <= 0.0):
        raise SpecError(f"{what}: {path}: time_s must be strictly increasing")
    return times_arr, np.array(values)


def linear(spec: _Spec, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """A SPEC evaluated at times ``t`` (s): piecewise linear, constant beyond the ends."""
    if isinstance(spec, float):
        return np.full_like(t, spec)
    return np.interp(t, spec[0], spec[1])


def excerpt(value: object, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters with an ellipsis (user text quoted in a message)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"


def output_rows(duration_s: float, dt_s: float, max_rows: int = MAX_OUTPUT_ROWS) -> int:
    """Rows of the output of ``duration_s`` at ``dt_s`` (row 0 included), checked before anything is
    allocated: raises :class:`SpecError` with the figure when they exceed ``max_rows``."""
    steps = duration_s / dt_s
    if not math.isfinite(steps) or steps + 2 > max_rows:
        figure = f"{steps:.3g}" if math.isfinite(steps) else "too many"
        raise SpecError(
            f"--duration {duration_s:g} s at --dt {dt_s:g} s gives {figure} output rows, over the limit of "
            f"{max_rows} (raise it with --max-rows, or use a larger --dt or a shorter --duration)"
        )
    return math.floor(steps + 1e-9) + 2


def time_grid(duration_s: float, dt_s: float, max_rows: int = MAX_OUTPUT_ROWS) -> NDArray[np.float64]:
    """Output times in s: ``k * dt`` rounded to 1e-12 s up to ``duration`` (plus ``duration`` if off grid).

    Raises :class:`SpecError` when the grid would have more than ``max_rows`` rows (see
    :func:`output_rows`)."""
    output_rows(duration_s, dt_s, max_rows)
    n = math.floor(duration_s / dt_s + 1e-9)
    t = np.round(np.arange(n + 1) * dt_s, 12)
    if duration_s - t[-1] > 1e-9 * dt_s:
        t = np.append(t, duration_s)
    return t


def _header_and_columns(result: object) -> tuple[tuple[str, ...], list[NDArray[np.float64]]]:
    header = tuple(getattr(type(result), "CSV_COLUMNS", CSV_HEADER))
    columns = [np.asarray(getattr(result, c), dtype=np.float64) for c in CSV_COLUMNS]
    return header, columns


def table_chunks(
    header: str, columns: Sequence[NDArray[np.float64]], separator: str = ",", rows: int | None = None
) -> Iterator[str]:
    """The text of a table in pieces: ``header`` as given, then one line per row of ``columns`` (equal
    lengths), each number written with ``repr`` (exact float64) and ``separator`` between them, ``\\n``
    at the end, ``rows`` rows a piece (default :data:`CSV_CHUNK_ROWS`, read when the table starts)."""
    yield header
    chunk = CSV_CHUNK_ROWS if rows is None else rows
    for start in range(0, len(columns[0]), chunk):
        block = np.column_stack([c[start : start + chunk] for c in columns]).tolist()
        yield "".join(separator.join(repr(x) for x in row) + "\n" for row in block)


def _csv_chunks(result: object) -> Iterator[str]:
    """The CSV text in pieces of at most :data:`CSV_CHUNK_ROWS` rows (header first)."""
    header, columns = _header_and_columns(result)
    yield from table_chunks(",".join(header) + "\n", columns)


def csv_text(result: object) -> str:
    """The CSV text of a core ``SimulationResult`` (format in the module docstring)."""
    return "".join(_csv_chunks(result))


def write_chunks(chunks: Iterable[str], output: str | os.PathLike[str] | None) -> None:
    """Write the text pieces ``chunks`` to the file ``output`` (None or ``"-"``: standard output) as they
    come. A file is written under a temporary name beside it and renamed when complete, so an
    interrupted run never leaves a truncated CSV under the requested name."""
    if output is None or output == "-":
        for chunk in chunks:
            sys.stdout.write(chunk)
        sys.stdout.flush()
        return
    target = Path(output)
    partial = target.with_name(f".{target.name}.partial")
    try:
        with partial.open("w", encoding="utf-8", newline="\n") as handle:
            for chunk in chunks:
                handle.write(chunk)
        os.replace(partial, target)
    except BaseException:
        with contextlib.suppress(OSError):
            partial.unlink()
        raise


def write_csv_output(result: object, output: str | os.PathLike[str] | None) -> None:
    """Write ``result`` as CSV to the file ``output`` (None or ``"-"``: standard output), a chunk of rows
    at a time (see :func:`write_chunks`)."""
    write_chunks(_csv_chunks(result), output)


def _chunk_times(duration_s: float, dt_s: float, k0: int, k1: int, last: bool) -> NDArray[np.float64]:
    t = np.round(np.arange(k0, k1 + 1) * dt_s, 12)
    if last and duration_s - t[-1] > 1e-9 * dt_s:
        t = np.append(t, duration_s)
    return t


def _pieces(
    duration_s: float, dt_s: float, activation: _Spec, path: _Spec, stimulus: _Spec | None
) -> Iterator[
    tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]
]:
    """(t, activation, path, stimulus) of each piece of the grid, inputs checked (SpecError)."""
    n = math.floor(duration_s / dt_s + 1e-9)
    k0 = 0
    while True:
        k1 = min(n, k0 + CSV_CHUNK_ROWS)
        t = _chunk_times(duration_s, dt_s, k0, k1, k1 == n)
        yield (t, *signals_on_grid(t, activation, path, stimulus))
        if k1 == n:
            return
        k0 = k1


def simulation_csv_chunks(
    block: BlockLike,
    duration_s: float,
    dt_s: float,
    activation: _Spec,
    path: _Spec,
    stimulus: _Spec | None = None,
    max_rows: int = MAX_OUTPUT_ROWS,
    interpolation: str = "linear",
) -> Iterator[str]:
    """The CSV text of a run (header first), simulated and formatted :data:`CSV_CHUNK_ROWS` rows at a
    time, so memory does not grow with the duration.

    ``activation``, ``path`` and ``stimulus`` are SPECs (:func:`read_spec`: a number or (times, values)).
    The grid is :func:`time_grid`'s; each piece continues the previous one (``simulate(resume=True)``),
    which gives the bits of one call over the whole grid. ``interpolation`` is the block's: "linear"
    between the rows of the grid, or "hold" (each row's inputs held until the next row, FMI 2.0
    co-simulation). Every input is checked against the command line's ranges (:class:`SpecError`) in a
    first pass, before anything is simulated or yielded.
    """
    output_rows(duration_s, dt_s, max_rows)
    for _ in _pieces(duration_s, dt_s, activation, path, stimulus):
        pass
    return _simulated_chunks(block, duration_s, dt_s, activation, path, stimulus, interpolation)


def _simulated_chunks(
    block: BlockLike,
    duration_s: float,
    dt_s: float,
    activation: _Spec,
    path: _Spec,
    stimulus: _Spec | None,
    interpolation: str,
) -> Iterator[str]:
    first = True
    for t, act, path_m, stim in _pieces(duration_s, dt_s, activation, path, stimulus):
        result = block.simulate(t, act, path_m, stim, resume=not first, interpolation=interpolation)
        columns = [np.asarray(getattr(result, c), dtype=np.float64)[0 if first else 1 :] for c in CSV_COLUMNS]
        text = "".join(",".join(repr(x) for x in row) + "\n" for row in np.column_stack(columns).tolist())
        # the header goes out with the first piece: a run refused at its start writes nothing
        yield (",".join(CSV_HEADER) + "\n" + text) if first else text
        first = False


def signals_on_grid(
    t: NDArray[np.float64], activation: _Spec, path: _Spec, stimulus: _Spec | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    """(activation, path_length_m, stimulus or None) of the SPECs at times ``t``, checked against the
    command line's ranges (:class:`SpecError`)."""
    path_m = linear(path, t)
    if np.any(path_m <= 0.0):
        raise SpecError("--path-length must be positive (metres)")
    act = linear(activation, t)
    stim = None if stimulus is None else linear(stimulus, t)
    check_signal_ranges(act, stim)
    return act, path_m, stim


def check_signal_ranges(activation: ArrayLike, stimulus: ArrayLike | None = None) -> None:
    """The defined input ranges of the command line: activation in [0, 1] (a percentage typed for a
    fraction is refused, not saturated), stimulus in [0, MAX_STIMULUS_PPS] pulses/s. Raises
    :class:`SpecError` naming the first offending value and its time index."""
    act = np.asarray(activation, dtype=np.float64)
    bad = np.flatnonzero((act < 0.0) | (act > 1.0))
    if bad.size:
        raise SpecError(
            f"--activation must lie in [0, 1] (a fraction, not a percentage), got {act.flat[bad[0]]:g}"
        )
    if stimulus is not None:
        stim = np.asarray(stimulus, dtype=np.float64)
        bad = np.flatnonzero((stim < 0.0) | (stim > MAX_STIMULUS_PPS))
        if bad.size:
            raise SpecError(
                f"--stimulus must lie in [0, {MAX_STIMULUS_PPS:g}] pulses/s, got {stim.flat[bad[0]]:g}"
            )
