"""Running a study on Dask (docs/studies.md "Running").

By default a :class:`dask.distributed.LocalCluster` with one single-threaded worker process per core is
started and stopped around the study; ``scheduler`` connects to an existing cluster instead, and
``client`` uses a :class:`dask.distributed.Client` the caller owns (never closed here). The variants are
cut into chunks of the study's ``chunk_size``; each chunk is one task running one
:class:`~vm_studio.core.MuscleBatch` (vm_studio.study.chunk). At most a few tasks per worker are in
flight, and each finished chunk is written before the next is gathered, so the client's memory does not
grow with the number of variants.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from vm_studio.study.chunk import StudyPayload, run_chunk
from vm_studio.study.output import StudyError, StudyOutput, _now
from vm_studio.study.studyfile import Study, load_study

__all__ = ["StudyProgress", "make_payload", "run_study"]


@dataclass(frozen=True)
class StudyProgress:
    """Progress of a running study: variants and chunks done (those of an earlier run included) out of
    the total; ``resumed_variants`` were already done when this run started; ``elapsed_s`` since its
    workers were ready."""

    done_variants: int
    total_variants: int
    done_chunks: int
    total_chunks: int
    resumed_variants: int
    elapsed_s: float


def make_payload(study: Study) -> StudyPayload:
    """The picklable data a worker needs to run chunks of ``study`` (the databases as text)."""
    from vm_studio.model.storage import dumps_fiber_db, dumps_muscle_db

    # only the studied muscles: a muscle's variant, validation and compiled block depend on its own row,
    # its name's uniqueness (duplicates are kept) and the fibre-type database
    studied = study.muscle_db.copy()
    studied.muscles = [m for m in studied.muscles if m.name in study.muscles]
    muscle_text = dumps_muscle_db(studied)
    fiber_text = dumps_fiber_db(study.muscle_db.fiber_db)
    key = hashlib.sha256((muscle_text + "\0" + fiber_text).encode("utf-8")).hexdigest()
    traces = study.traces
    return StudyPayload(
        key=key,
        muscle_text=muscle_text,
        fiber_text=fiber_text,
        muscles=study.muscles,
        parameters=study.parameters,
        inputs=study.inputs,
        muscle_inputs=study.muscle_inputs,
        duration_s=study.duration_s,
        dt_s=study.dt_s,
        scheme=study.scheme,
        interpolation=study.interpolation,
        trace_signals=traces.signals if traces else (),
        decimate=traces.decimate if traces else 1,
        onset_s=study.rise_time_onset_s,
    )


def require_packages(study: Study) -> None:
    """Raise StudyError naming the packages of the ``study`` extra this study needs and does not find."""
    import importlib.util

    needed = {"dask.distributed": "dask[distributed]", "pandas": "pandas", "pyarrow": "pyarrow"}
    if study.traces is not None:
        needed["zarr"] = "zarr"
    if study.sensitivity is not None:
        needed.update({"SALib": "SALib", "matplotlib": "matplotlib"})
    missing = []
    for module, package in needed.items():
        try:
            found = importlib.util.find_spec(module) is not None
        except ModuleNotFoundError:  # the parent package is missing
            found = False
        if not found:
            missing.append(package)
    if missing:
        raise StudyError(
            f"studies need the packages of the 'study' extra; missing: {', '.join(missing)} "
            "(pip install 'vm-studio[study]')"
        )


def default_workers() -> int:
    """One worker per core available to this process."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


#: Module every LocalCluster worker imports at its start (vm_studio.study.worker_setup).
WORKER_PRELOAD = "vm_studio.study.worker_setup"


#: The worker processes started in a process group of their own (kept: multiprocessing reaps them).
_SPAWNED_IN_OWN_GROUP: list = []


@contextlib.contextmanager
def _workers_in_their_own_process_group():
    """While the cluster starts, start every worker process in a process group of its own (POSIX,
    Python 3.11+): Ctrl-C on a terminal (SIGINT to the terminal's foreground process group) then never
    reaches a worker, not even one still starting. Yields whether this is in effect.

    multiprocessing's spawn start method launches its processes through
    ``multiprocessing.util.spawnv_passfds(path, args, passfds)`` (path and arguments of the new
    interpreter, the descriptors it keeps, its pid returned); for the start-up it is replaced by the
    same launch through :class:`subprocess.Popen` with ``process_group=0``."""
    import multiprocessing.util as mp_util
    import subprocess
    import sys

    original = getattr(mp_util, "spawnv_passfds", None)  # private to multiprocessing: not guaranteed
    if original is None or sys.version_info < (3, 11) or not hasattr(os, "setpgid"):
        yield False
        return

    def spawnv_passfds(path, args, passfds):
        process = subprocess.Popen(
            list(args), executable=path, close_fds=True, pass_fds=tuple(sorted(map(int, passfds))),
            process_group=0,
        )  # fmt: skip
        _SPAWNED_IN_OWN_GROUP.append(process)  # multiprocessing waits for it, not subprocess
        return process.pid

    mp_util.spawnv_passfds = spawnv_passfds
    try:
        yield True
    finally:
        mp_util.spawnv_passfds = original


@contextlib.contextmanager
def _ctrl_c_deferred():
    """A Ctrl-C while the block runs is remembered and raised as KeyboardInterrupt after it (main
    thread only), so that the cluster is whole, and closed, when the interrupt is handled; if the block
    fails after a Ctrl-C, KeyboardInterrupt is raised instead of its error."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGINT"):
        yield
        return
    pressed: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, _frame: pressed.append(signum))
    try:
        yield
    except Exception:
        if pressed:  # what failed was interrupted (a process killed as it started, say)
            raise KeyboardInterrupt from None
        raise
    finally:
        signal.signal(signal.SIGINT, previous)
    if pressed:
        raise KeyboardInterrupt


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """Start processes with SIGINT ignored (inherited by the workers), where they cannot be started in
    a process group of their own: only this process must handle Ctrl-C, and one during the start-up
    is not seen."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGINT"):
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _start_local_cluster(n: int):
    """A LocalCluster of ``n`` single-threaded worker processes, started so that Ctrl-C reaches only
    this process (the run stops, writes what is finished, then closes the cluster): the workers are
    started in process groups of their own and a Ctrl-C during the start-up raises KeyboardInterrupt
    once the cluster is up, after closing it; where process groups are not available, the workers
    inherit SIGINT ignored. The workers that the cluster restarts later leave the terminal's group as
    they start (WORKER_PRELOAD)."""
    from dask.distributed import LocalCluster

    cluster = None
    try:
        with contextlib.ExitStack() as guards:
            grouped = guards.enter_context(_workers_in_their_own_process_group())
            guards.enter_context(_ctrl_c_deferred() if grouped else _workers_ignore_ctrl_c())
            cluster = LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                silence_logs=logging.ERROR,
                dashboard_address=":0",
                preload=[WORKER_PRELOAD],
            )
    except KeyboardInterrupt:
        if cluster is not None:
            cluster.close()
        raise
    return cluster


@contextlib.contextmanager
def dask_client_for(client, scheduler: str | None, workers: int | None, timeout_s: float, log):
    """The client to run on (a context manager): ``client`` itself (never closed here), one connected
    to ``scheduler`` (StudyError if unreachable within ``timeout_s``), or that of a LocalCluster of
    ``workers`` processes (default one per core) started and closed here, with Ctrl-C for this process
    only (:func:`_start_local_cluster`)."""
    if client is not None:
        yield client
        return
    from dask.distributed import Client

    if scheduler:
        try:
            own = Client(scheduler, timeout=f"{timeout_s}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            detail = " ".join(str(exc).split()) or type(exc).__name__
            raise StudyError(f"cannot reach the Dask scheduler at {scheduler}: {detail}") from None
        try:
            yield own
        finally:
            own.close()
        return
    n = workers or default_workers()
    if n < 1:
        raise StudyError(f"the number of workers must be >= 1, got {n}")
    try:
        cluster = _start_local_cluster(n)
    except (OSError, RuntimeError, TimeoutError) as exc:
        detail = " ".join(str(exc).split()) or type(exc).__name__
        raise StudyError(
            f"cannot start a local Dask cluster of {n} workers: {detail} (a script that runs a study must "
            "guard it with 'if __name__ == \"__main__\":', as worker processes import the main module)"
        ) from None
    distributed_log = logging.getLogger("distributed")
    level = distributed_log.level
    try:
        own = Client(cluster, set_as_default=False)
        try:
            yield own
        except BaseException:
            # an interrupted or failed run: the cluster is torn down under running tasks, and the
            # scheduler's and client's complaints about the closing connections (tracebacks at warning
            # level) say nothing to the user; the run's own message does
            distributed_log.setLevel(logging.CRITICAL)
            raise
        finally:
            own.close()
    finally:
        cluster.close()
        distributed_log.setLevel(level)


def dashboard_text(client) -> str:
    link = getattr(client, "dashboard_link", None)  # a caller's client may be a wrapper without it
    if not link:
        return "Dask dashboard: not available"
    try:
        import bokeh  # noqa: F401
    except ImportError:
        return f"Dask dashboard: {link} (needs the bokeh package to show anything)"
    return f"Dask dashboard: {link}"


def run_study(
    study: Study | str | Path,
    output: str | Path,
    *,
    client=None,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: Callable[[StudyProgress], None] | None = None,
    log: Callable[[str], None] | None = None,
    connect_timeout_s: float = 10.0,
    return_summary: bool = True,
):
    """Run a study and write its output folder; returns the summary as a pandas DataFrame.

    Parameters
    ----------
    study : Study or path of a study file
    output : folder for manifest.json, summary.parquet, chunks/ and traces.zarr (created if missing)
    client : dask.distributed.Client, optional
        Run on this client (the caller's; not closed).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``) to run on.
    workers : int, optional
        Workers of the LocalCluster started when neither ``client`` nor ``scheduler`` is given
        (default: one per core, each single-threaded).
    resume : bool
        Continue the study in ``output``: run only the chunks not finished yet. The study file and the
        databases must be those it was started with. The summary is the one of an uninterrupted run.
    progress : callable(StudyProgress), optional
        Called at the start and after each finished chunk.
    log : callable(str), optional
        Receives one-line messages (the dashboard address, the sensitivity outputs).
    connect_timeout_s : float
        How long to try to reach ``scheduler``.
    return_summary : bool
        Read summary.parquet back and return it (False: return None; memory then stays bounded for any
        number of variants).

    Raises
    ------
    VMFileError
        For a bad study file.
    StudyError
        For an unusable output folder, an unreachable scheduler, or chunks that failed to run (the
        finished ones are kept: run again with ``resume=True``).
    KeyboardInterrupt
        After the finished chunks are written (summary.parquet holds them, the manifest says
        "interrupted").
    """
    if not isinstance(study, Study):
        study = load_study(study)
    log = log or (lambda _message: None)
    require_packages(study)
    payload = make_payload(study)
    rows, _ = study.variant_rows()
    out = StudyOutput(output, study, payload, len(rows), resume=resume)
    size = study.chunk_size
    done = out.done_chunks()
    missing = [c for c in range(out.n_chunks) if c not in done]

    def variants_in(chunks) -> int:
        return sum(min(size, len(rows) - c * size) for c in chunks)

    resumed = variants_in(done)
    state = {"variants": resumed, "chunks": len(done), "start": time.perf_counter()}

    def report() -> None:
        if progress is not None:
            progress(
                StudyProgress(
                    state["variants"],
                    len(rows),
                    state["chunks"],
                    out.n_chunks,
                    resumed,
                    time.perf_counter() - state["start"],
                )
            )

    failures: list[str] = []
    try:
        if not missing:
            report()
        else:
            with dask_client_for(client, scheduler, workers, connect_timeout_s, log) as dask_client:
                log(dashboard_text(dask_client))
                state["start"] = time.perf_counter()  # rates and ETA from here, without the cluster's start
                report()
                # a caller's client may be a wrapper of a distributed.Client, without its scheduler
                address = getattr(getattr(dask_client, "scheduler", None), "address", None)
                out.write_manifest(scheduler=address, status="running")
                _execute(dask_client, payload, rows, missing, size, out, state, report, failures)
    except KeyboardInterrupt:
        _close(out, "interrupted")
        raise
    except BaseException:
        _close(out, "incomplete")
        raise
    if failures:
        _close(out, "incomplete")
        raise StudyError(
            f"{len(failures)} of {out.n_chunks} chunks failed to run (first: {failures[0]}); the finished "
            f"chunks are kept in {out.folder}: run again with --resume (resume=True)"
        )
    _close(out, "complete")
    summary = out.read_summary() if (return_summary or study.sensitivity) else None
    if study.sensitivity is not None and summary is not None:
        from vm_studio.study.sensitivity import write_sensitivity

        for message in write_sensitivity(study, summary, out.folder):
            log(message)
    return summary if return_summary else None


def _close(out: StudyOutput, status: str) -> None:
    """Write summary.parquet from the finished chunks and the manifest's final state."""
    done = out.done_chunks()
    out.write_summary()
    out.write_manifest(
        status=status,
        chunks_done=len(done),
        finished_utc=_now() if status == "complete" else None,
    )


def _execute(client, payload, rows, missing, size, out, state, report, failures) -> None:
    from dask.distributed import as_completed

    try:
        n_threads = max(1, sum(client.nthreads().values()))
    except Exception:  # a client that cannot tell (never fatal): assume a small cluster
        n_threads = 2
    in_flight = max(4, 3 * n_threads)
    payload_future = client.scatter(payload, broadcast=True, hash=False)
    pending = iter(missing)
    chunk_of = {}
    completed = None
    initial = []

    def submit_next() -> bool:
        chunk = next(pending, None)
        if chunk is None:
            return False
        first = chunk * size
        future = client.submit(
            run_chunk,
            payload_future,
            chunk,
            first,
            rows[first : first + size],
            pure=False,
            key=f"vm-studio-chunk-{payload.key[:8]}-{chunk}-{os.urandom(4).hex()}",
        )
        chunk_of[future.key] = (chunk, future)
        if completed is None:
            initial.append(future)
        else:
            completed.add(future)
        return True

    for _ in range(in_flight):
        if not submit_next():
            break
    completed = as_completed(initial, loop=client.loop)
    try:
        for future in completed:
            chunk, _ = chunk_of.pop(future.key)
            try:
                result = future.result()
            except Exception as exc:  # a worker died or the task raised: the chunk stays missing
                failures.append(f"chunk {chunk}: {type(exc).__name__}: {' '.join(str(exc).split())}")
            else:
                out.write_chunk(result)
                state["variants"] += min(size, len(rows) - chunk * size)
                state["chunks"] += 1
                out.manifest["chunks_done"] = state["chunks"]
            future.release()
            report()
            submit_next()
    finally:
        leftover = [f for _, f in chunk_of.values()]
        if leftover:
            with contextlib.suppress(Exception):
                client.cancel(leftover)
        with contextlib.suppress(Exception):
            client.cancel([payload_future])
