"""Radau references stored as test data, so that the suite does not integrate them on every run.

``stored_reference(key, params, times_s, activation, path_length_m, **options)`` takes the arguments of
:func:`vm_studio.reference.radau.reference_simulate` and returns the reference stored in
``tests/core/data/references/<key>.npz``. Each file carries a fingerprint of everything the reference
depends on: the block's parameters, the time grid, the inputs sampled on the grid and between its
points, the solver options, and the sources of the reference integrator and of the model code it runs
(``vm_studio/core/elements.py``, ``initial.py``, ``ranges.py``). A missing file, or one made
for other inputs, fails the test with the command that regenerates the files:

    python benchmarks/make_test_references.py

(which runs the modules that use stored references with ``VM_STUDIO_WRITE_REFERENCES=1``: they then
compute every reference with Radau and write it). ``test_stored_references.py`` recomputes one stored
reference and compares it, so that a change of the model that leaves the fingerprints alone is caught.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
from pathlib import Path

import numpy as np
import pytest

import vm_studio.core.elements as elements
import vm_studio.reference.radau as radau
from vm_studio.reference.radau import ReferenceResult, reference_simulate

DATA = Path(__file__).resolve().parent / "data" / "references"
WRITE_ENV = "VM_STUDIO_WRITE_REFERENCES"
REGENERATE = "python benchmarks/make_test_references.py"
#: The reference integrator and the model code it runs (elements, initial state, ranges).
_SOURCES = (
    Path(radau.__file__),
    *(Path(elements.__file__).parent / name for name in ("elements.py", "initial.py", "ranges.py")),
)
_TRACES = ("time_s", "force_n", "force_f0", "fascicle_length_l0", "fascicle_velocity_l0_per_s")


def _feed(digest, value) -> None:
    if isinstance(value, np.ndarray):
        digest.update(f"{value.dtype.str}{value.shape}".encode())
        digest.update(np.ascontiguousarray(value).tobytes())
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        for field in dataclasses.fields(value):
            digest.update(field.name.encode() + b"=")
            _feed(digest, getattr(value, field.name))
    elif isinstance(value, dict):
        for name in sorted(value):
            digest.update(str(name).encode() + b"=")
            _feed(digest, value[name])
    elif isinstance(value, list | tuple):
        for item in value:
            _feed(digest, item)
    else:
        digest.update(repr(value).encode())
    digest.update(b";")


def fingerprint(params, times_s, activation, path_length_m, options: dict) -> str:
    """SHA-256 of the reference's inputs (see the module docstring)."""
    times = np.asarray(times_s, dtype=float)
    probe = np.concatenate([times, 0.5 * (times[1:] + times[:-1])])
    digest = hashlib.sha256()
    _feed(digest, params)
    _feed(digest, times)
    for signal in (activation, path_length_m, options.get("stimulus_pps")):
        if signal is not None:
            _feed(digest, np.array([float(signal(float(x))) for x in probe]))
    _feed(digest, {k: v for k, v in options.items() if k != "stimulus_pps"})
    for source in _SOURCES:
        digest.update(source.read_bytes())
    return digest.hexdigest()


def stored_reference(key: str, params, times_s, activation, path_length_m, **options) -> ReferenceResult:
    """The stored Radau reference ``key`` for these arguments (those of ``reference_simulate``)."""
    path = DATA / f"{key}.npz"
    expected = fingerprint(params, times_s, activation, path_length_m, options)
    if os.environ.get(WRITE_ENV) == "1":
        ref = reference_simulate(params, times_s, activation, path_length_m, **options)
        DATA.mkdir(parents=True, exist_ok=True)
        arrays = {name: getattr(ref, name) for name in _TRACES}
        tmp = path.with_suffix(".tmp.npz")
        np.savez_compressed(
            tmp, fingerprint=np.array(expected), n_segments=ref.n_segments, n_rhs=ref.n_rhs, **arrays
        )
        os.replace(tmp, path)
        return ref
    if not path.exists():
        pytest.fail(f"stored reference {path.name} is missing; regenerate the references: {REGENERATE}")
    with np.load(path) as data:
        if str(data["fingerprint"]) != expected:
            pytest.fail(
                f"stored reference {path.name} was made for other inputs (parameters, inputs, solver "
                f"options or the reference integrator changed); regenerate the references: {REGENERATE}"
            )
        return ReferenceResult(
            **{name: data[name].copy() for name in _TRACES},
            n_segments=int(data["n_segments"]),
            n_rhs=int(data["n_rhs"]),
        )
