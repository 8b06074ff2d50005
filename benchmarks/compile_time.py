"""Cold compile time of the numba kernel: what a user waits for on the first run of the app, of a
study worker or of an exported block (later runs load numba's cache in about a second).

Each run starts a fresh interpreter with an empty ``NUMBA_CACHE_DIR`` and times the first short
simulation (compile included; one compiled kernel serves every scheme) and then a second, cached
interpreter (cache load only).
The numbers of the compiled functions are printed too (numba's compile events, inclusive times, so
nested functions are counted in their callers as well).

    python benchmarks/compile_time.py [--repeat 1]

Measured figures are in docs/numerics.md ("Compile time").
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

_CHILD = textwrap.dedent(
    """
    import collections, json, time
    import numpy as np
    from numba.core import event
    from vm_studio.core import MuscleBatch
    from vm_studio.reference.fixtures import mixed_muscle

    params = mixed_muscle()
    out = {}
    with event.install_recorder("numba:compile") as rec:
        start = time.perf_counter()
        batch = MuscleBatch([params], dt=1e-3, scheme="auto")
        length_m = float(np.mean(batch.path_length_range_m[0]))
        t = np.arange(50) * 1e-3
        batch.simulate(t, np.full(50, 0.5), np.full(50, length_m))
        out["first_call_s"] = time.perf_counter() - start
    inclusive = collections.defaultdict(float)
    started = {}
    for stamp, ev in rec.buffer:
        disp = ev.data.get("dispatcher")
        key = disp.py_func.__qualname__ if disp is not None else "?"
        if ev.is_start:
            started[key] = stamp
        else:
            inclusive[key] += stamp - started.pop(key, stamp)
    out["functions"] = sorted(inclusive.items(), key=lambda kv: -kv[1])[:12]
    print(json.dumps(out))
    """
)


def _run(cache_dir: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    env.pop("VM_STUDIO_NO_NUMBA", None)
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD], cwd=REPO, env=env, capture_output=True, text=True, check=True
    )
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=1, help="cold compiles to time (default 1)")
    args = ap.parse_args(argv)
    for i in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="vm-numba-cache-") as cache:
            cold = _run(cache)
            warm = _run(cache)
        cold_s, warm_s = cold["first_call_s"], warm["first_call_s"]
        print(f"run {i + 1}: first call {cold_s:6.1f} s cold, {warm_s:5.2f} s cached")
        print("    compiled functions (inclusive s):")
        for name, secs in cold["functions"]:
            print(f"      {secs:6.1f}  {name}")


if __name__ == "__main__":
    main()
