"""Throughput of studies: a serial loop over MuscleBatch against Dask with 1 and 2 workers (run by hand).

Scenario: ``--variants`` variants (default 10,000) of biceps_long of ``databases/human_arm.yaml`` (10 motor
units), ``--duration`` s (default 2) at 1 ms, isometric near L0 with a step of full activation at 0.1 s;
a random design over the S fraction (F takes the rest) and the S type's TF1 (x 0.8-1.2), chunks of
``--chunk-size`` variants. Three runs of the same variants, all in this process's machine:

- serial: the chunks run one after the other in this process (:func:`vm_studio.study.chunk.run_chunk`:
  build, validate, compile, one MuscleBatch per chunk, metrics), no Dask;
- Dask, 1 worker and 2 workers: :func:`vm_studio.study.run_study` on a LocalCluster of single-threaded
  worker processes, summaries written to a temporary folder (the cluster's start-up and the workers'
  first kernel load are timed apart and not counted).

Targets checked at the end: 2 workers >= 1.8x faster than 1; Dask with 1 worker within 10 % of the serial
loop. Beside them, the machine's own parallel scaling: the throughput of two serial loops run at once in two
processes (no Dask) over one loop's, the ceiling of any 2-worker speed-up on this machine.
``--memory-variants N`` (default 100,000; 0 to skip) runs a separate client process through a study of N
short variants (0.05 s, summaries only) and reports its peak memory (target: under 1 GB).

    python benchmarks/sweep.py [--variants 10000] [--duration 2] [--chunk-size 100] [--memory-variants 100000]

Measured figures are in the README ("Studies").
"""

from __future__ import annotations

import argparse
import logging
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

STUDY = """\
format: vm-studio-study
version: 1
muscle_database: {db}
muscles: [biceps_long]
duration_s: {duration}
dt_s: 0.001
inputs:
  activation: {{shape: step, time_s: 0.1, before: 0.0, after: 1.0}}
  path_length_m: 0.39
parameters:
  - {{name: composition.S.fraction, lower: 0.1, upper: 0.9, balance: F}}
  - {{name: fiber_type.S.tf1_ms, lower: 0.8, upper: 1.2, relative: true}}
design: {{type: random, n: {n}, seed: 1}}
chunk_size: {chunk}
"""


def make_study(n: int, duration: float, chunk: int):
    from vm_studio.study import loads_study

    text = STUDY.format(
        db=(REPO / "databases" / "human_arm.yaml").as_posix(), duration=duration, n=n, chunk=chunk
    )
    return loads_study(text, REPO / "benchmarks" / "sweep_study.yaml")


def serial(study) -> float:
    from vm_studio.study.chunk import run_chunk
    from vm_studio.study.runner import make_payload

    payload = make_payload(study)
    rows, _ = study.variant_rows()
    size = study.chunk_size
    run_chunk(payload, 0, 0, rows[:2])  # load the kernel (numba cache)
    start = time.perf_counter()
    for first in range(0, len(rows), size):
        run_chunk(payload, first // size, first, rows[first : first + size])
    return time.perf_counter() - start


def on_dask(study, workers: int) -> tuple[float, float]:
    from dask.distributed import Client, LocalCluster

    from vm_studio.study import run_study
    from vm_studio.study.chunk import run_chunk
    from vm_studio.study.runner import make_payload

    start = time.perf_counter()
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, silence_logs=logging.ERROR
    )
    client = Client(cluster)
    payload = make_payload(study)
    rows, _ = study.variant_rows()
    warm = [
        client.submit(run_chunk, payload, 0, 0, rows[:2], pure=False, workers=[w]) for w in client.nthreads()
    ]
    client.gather(warm)
    startup = time.perf_counter() - start
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        run_study(study, Path(folder) / "out", client=client, return_summary=False)
        wall = time.perf_counter() - start
    client.close()
    cluster.close()
    return wall, startup


def machine_scaling(n: int, duration: float, chunk: int) -> float:
    """Throughput of two serial loops run at once in two processes over that of one (the machine's own
    parallel scaling, without Dask: the ceiling of any 2-worker speed-up here)."""
    command = [sys.executable, __file__, "--serial-child", str(n), "--duration", str(duration)]
    command += ["--chunk-size", str(chunk)]
    alone = float(subprocess.run(command, check=True, capture_output=True, text=True).stdout)
    pair = [subprocess.Popen(command, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    together = max(float(p.communicate()[0]) for p in pair)
    return 2.0 * alone / together


def memory_child(n: int) -> None:
    """Run a study of ``n`` short variants (summaries only) and print this process's peak RSS in MB."""
    from vm_studio.study import run_study

    study = make_study(n, 0.05, 100)
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        run_study(study, Path(folder) / "out", workers=2, return_summary=False)
        wall = time.perf_counter() - start
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux
    print(f"{peak_mb:.0f} {wall:.1f}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=10_000)
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time per variant, s")
    parser.add_argument("--chunk-size", type=int, default=100)
    parser.add_argument("--memory-variants", type=int, default=100_000, help="0 skips the memory run")
    parser.add_argument("--memory-child", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--serial-child", type=int, default=0, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.memory_child:
        memory_child(args.memory_child)
        return 0
    if args.serial_child:
        print(serial(make_study(args.serial_child, args.duration, args.chunk_size)))
        return 0
    study = make_study(args.variants, args.duration, args.chunk_size)
    n = study.n_variants
    print(
        f"{n} variants x {args.duration:g} s of biceps_long (10 units) at 1 ms, chunks of {args.chunk_size}"
    )
    t_serial = serial(study)
    t_one, start_one = on_dask(study, 1)
    t_two, start_two = on_dask(study, 2)
    rows = [
        ("serial loop (run_chunk, no Dask)", t_serial, ""),
        ("Dask LocalCluster, 1 worker", t_one, f"start-up {start_one:.1f} s"),
        ("Dask LocalCluster, 2 workers", t_two, f"start-up {start_two:.1f} s"),
    ]
    print(f"{'case':<36} {'wall s':>8} {'variants/s':>11} {'vs serial':>10}  note")
    for name, wall, note in rows:
        print(f"{name:<36} {wall:8.2f} {n / wall:11.1f} {t_serial / wall:9.2f}x  {note}")
    speedup = t_one / t_two
    overhead = t_one / t_serial - 1.0
    print(f"2 workers vs 1: {speedup:.2f}x (target >= 1.8x): {'ok' if speedup >= 1.8 else 'MISSED'}")
    ceiling = machine_scaling(max(200, n // 5), args.duration, args.chunk_size)
    print(f"this machine, two serial loops at once in two processes (no Dask): {ceiling:.2f}x one loop")
    verdict = "ok" if overhead <= 0.10 else "MISSED"
    print(f"Dask 1 worker vs serial: {100 * overhead:+.1f} % (target within 10 %): {verdict}")
    if args.memory_variants:
        out = subprocess.run(
            [sys.executable, __file__, "--memory-child", str(args.memory_variants)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout.split()
        peak_mb, wall = float(out[0]), float(out[1])
        print(
            f"client peak memory, {args.memory_variants} variants x 0.05 s, summaries only: {peak_mb:.0f} MB "
            f"in {wall:.0f} s (target < 1024 MB): {'ok' if peak_mb < 1024 else 'MISSED'}"
        )
    return 0


if __name__ == "__main__":  # worker processes import this file: the benchmark runs only from the command line
    raise SystemExit(main())
