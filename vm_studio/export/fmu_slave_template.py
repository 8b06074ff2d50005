"""FMI 2.0 co-simulation slave of one exported Virtual Muscle block (template).

:mod:`vm_studio.export.fmu` copies this file into every FMU it builds, replacing the ``CONFIG`` literal
and the class line marked ``@@CLASS@@``. The FMU's ``resources/`` folder then holds this script, a
verbatim exported block package (``_vm_core`` + the muscle's module, see ``vm_studio.export.package``)
and pythonfmu's own Python files; the FMU needs a Python 3 interpreter with numpy at run time (numba
is used when present, for speed only), and never imports ``vm_studio``.

Semantics (documented in docs/using-muscles.md):

- Inputs ``activation`` (1), ``path_length_m`` (m) [and ``stimulus_pps`` (pps) in FES mode] follow FMI 2.0
  co-simulation: the values set before ``fmi2DoStep(t, h)`` are the inputs at t and are held over the
  step (zero-order hold; ``canInterpolateInputs`` is false: pythonfmu's wrapper does not pass
  ``fmi2SetRealInputDerivatives`` on). The FMU's output at t_k+1 is therefore row k+1 of
  ``vm-studio simulate --interpolation hold`` driven by the host's samples (t_k, u(t_k)).
- ``fmi2DoStep(t, h)`` advances exactly ``h`` (any h > 0): in ceil(h / dt_s) equal internal steps (as
  ``vm-studio simulate`` splits a sample interval longer than dt), so the internal step (``dt_s``,
  default 1 ms) is independent of the host's communication step; a step shorter than dt_s is one
  internal step of h (of the core's shortest step, 1e-12 s, if h is shorter still).
- The initial state is computed when the host leaves initialisation mode
  (``MuscleBlock.reset(path_length_m, activation)`` with the inputs set at that time); the outputs then
  hold the initial values (row 0 of ``vm-studio simulate``).
- ``canGetAndSetFMUstate`` and ``canSerializeFMUstate``: a state holds every variable and the block's
  whole state (its arrays copied); restoring it and stepping again gives the same bits as the first
  time. Serialised states are JSON (the arrays' bytes in base64), refused with a message if they do not
  fit this FMU.
- Read-only facts of the muscle (PCSA, Ur, numbers of units and types) are local constants.
- With numba, the core is imported from a persistent copy outside the unpacked FMU
  (:func:`persistent_core`), so that numba's cache survives hosts that unpack the FMU afresh for each
  run; without numba, or where that copy cannot be made, from the FMU's own resources.
- Muscle parameters with a unit are settable before initialisation (causality parameter, variability
  fixed); the block is built from the exported ``PARAMETERS`` with those values substituted, so with
  the defaults the FMU runs exactly the exported block's arithmetic.

Defined ranges (the core's, ``_vm_core.ranges``; written into ``CONFIG`` and the modelDescription's
``min``/``max`` at export):

- ``dt_s`` and every settable parameter have a valid range (the core's DT_RANGE_S and
  ``BlockParameters`` SCALAR_RANGES). A value outside it is refused: its setter logs the parameter, the
  value and the range through the FMI logger (status error) and keeps the value, and leaving
  initialisation mode then fails with the same message.
- Activation outside [0, 1] (and an FES stimulus outside 0..1000 pps) is saturated at the communication
  point, as the core saturates the samples of ``vm-studio simulate``, and counted (communication points,
  the initial inputs included) in the outputs ``activation_clipped_count`` (and
  ``stimulus_clipped_count``); the first saturation is logged with status fmi2Warning.
- A path length outside the muscle's range (``MuscleBlock.path_length_range_m``; the defaults' range is
  the input's ``min``/``max``), a non-finite input, a communication step <= 0 or a
  ``currentCommunicationPoint`` that is not the FMU's time refuses the step: the reason (time, input,
  value) is logged with status fmi2Error and ``fmi2DoStep`` returns fmi2Discard with the FMU's state
  and outputs unchanged (the host may correct the inputs and step again, or restore a saved state).
  No output is ever NaN or infinite.

pythonfmu 0.7 returns only fmi2OK, fmi2Discard (``do_step`` returned False) and fmi2Fatal (any Python
exception) from its FMI functions: warnings and step errors reach the host as logged messages with
status fmi2Warning / fmi2Error (FMPy shows them with ``debug_logging=True``), and refusals that cannot
be a discarded step (leaving initialisation mode with refused parameters, a state that does not fit)
raise, which pythonfmu reports as fmi2Fatal. A message logged in the same call as an exception replaces
the exception's text in pythonfmu's report ("unknown error"), so the setters log (status error) and
return, and the refusals that raise do not log.

A Python host exits cleanly (see :func:`_release_wrapper_at_exit`): pythonfmu 0.7's Linux wrapper
releases its interpreter handle in a library destructor that runs after the C++ static destructors at
process exit, on a handle those have already freed (a use-after-free that aborts the host at random,
"corrupted double-linked list", exit code 134, after a finished simulation).
"""

from __future__ import annotations

import atexit
import base64
import ctypes
import glob
import hashlib
import importlib
import importlib.util
import json
import math
import os
import pkgutil
import shutil
import stat
import sys
import tempfile
import threading
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

if TYPE_CHECKING:
    from collections.abc import Callable, Mapping
    from types import ModuleType

    from numpy.typing import NDArray

# Replaced by vm_studio.export.fmu (one literal per FMU).
CONFIG: dict[str, Any]
CONFIG = {
    "package": "vm_blocks",
    "module": "muscle",
    "block_class": "Muscle",
    "muscle": "muscle",
    "fes": False,
    "dt_s": 0.001,
    # the core's DT_RANGE_S (s): valid values of dt_s; MIN_STEP_S: its shortest single step
    "dt_range_s": [1e-06, 0.01],
    "min_step_s": 1e-12,
    # the core's STIMULUS_MAX_PPS: the FES stimulus is saturated to 0..this
    "stimulus_max_pps": 1000.0,
    "initial_path_length_m": 0.1,
    "description": "Virtual Muscle block",
    "author": "VM Studio",
    "version": "0",
    # (name, value, unit, description, lowest, highest) of the settable scalar parameters
    # (BlockParameters fields; the range is the core's SCALAR_RANGES)
    "parameters": [],
    # (name, value, unit, description) of read-only informative values (local constants)
    "constants": [],
    # (name, value, description) of read-only integer values (local constants)
    "integers": [],
}


#: realpath of a wrapper library -> its handle, for the libraries whose release is scheduled
_RELEASED_AT_EXIT: dict[str, ctypes.CDLL] = {}


def _release_wrapper_at_exit(resources: str | None) -> bool:
    """In a Python host on Linux, release pythonfmu's interpreter handle at the interpreter's exit.

    pythonfmu 0.7's wrapper library (``binaries/linux64/<model>.so``, exported symbol
    ``finalizePythonInterpreter``) keeps a static ``std::shared_ptr`` to its interpreter state and
    clears it in an ELF destructor. A library still loaded at process exit (FMPy's ``dlclose`` does not
    unload it) has the shared_ptr's C++ static destructor run first, from ``exit()``, and the ELF
    destructor then assigns to the destroyed shared_ptr: a use-after-free of its control block
    (valgrind: "Invalid read ... finalizePythonInterpreter ... Address is inside a block free'd"), which
    corrupts the heap and aborts the host at random. Calling ``finalizePythonInterpreter`` from an
    :mod:`atexit` handler, which a Python host runs before ``exit()``, clears the pointer while it is
    valid; both destructors then find it empty. The handle only drops the library's own reference:
    a live FMU instance holds another, so the interpreter state lives on while any instance does.

    Only where the interpreter's main thread is the process's (a Python host): in a C host the wrapper
    initialises Python on a thread of its own and finalises it from the static destructor, and calling
    back into it from there would re-enter it. Returns whether the release is scheduled (once per
    library); a wrapper without the symbol (another pythonfmu) is left as it is.
    """
    if not resources or not sys.platform.startswith("linux"):
        return False
    if threading.main_thread().native_id != os.getpid():
        return False
    folder = os.path.join(os.path.dirname(os.path.abspath(resources)), "binaries", "linux64")
    for path in sorted(glob.glob(os.path.join(folder, "*.so"))):
        real = os.path.realpath(path)
        if real in _RELEASED_AT_EXIT:
            return True
        try:
            library = ctypes.CDLL(real)
            release = library.finalizePythonInterpreter
        except (OSError, AttributeError):
            continue
        release.argtypes, release.restype = [], None
        _RELEASED_AT_EXIT[real] = library
        atexit.register(release)
        return True
    return False


#: Environment variable naming the folder of the persistent core copies (see :func:`persistent_core`).
CACHE_ENV = "VM_STUDIO_CACHE_DIR"
CORE_FOLDER = "_vm_core"


def _numba_wanted() -> bool:
    """Whether the core copy will compile with numba here (the core's own rule, ``_vm_core._jit``)."""
    if os.environ.get("VM_STUDIO_NO_NUMBA"):
        return False
    if os.environ.get("NUMBA_DISABLE_JIT", "0").strip() not in ("", "0"):
        return False
    return importlib.util.find_spec("numba") is not None


def _cache_root() -> str:
    """``$VM_STUDIO_CACHE_DIR``, else the user's cache folder (``%LOCALAPPDATA%`` on Windows,
    ``$XDG_CACHE_HOME`` or ``~/.cache`` elsewhere) + ``vm-studio``."""
    chosen = os.environ.get(CACHE_ENV)
    if chosen:
        return os.path.abspath(os.path.expanduser(chosen))
    if sys.platform.startswith("win"):
        base = os.environ.get("LOCALAPPDATA") or os.path.join(os.path.expanduser("~"), "AppData", "Local")
    else:
        base = os.environ.get("XDG_CACHE_HOME", "")
        if not os.path.isabs(base):  # the XDG rule: a relative path is ignored
            base = os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.abspath(os.path.join(base, "vm-studio"))


def _tree_digest(folder: str) -> str:
    """SHA-256 of every file under ``folder`` (relative path and bytes) except ``__pycache__``."""
    digest = hashlib.sha256()
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            path = os.path.join(root, name)
            digest.update(os.path.relpath(path, folder).replace(os.sep, "/").encode("utf-8") + b"\0")
            with open(path, "rb") as handle:
                digest.update(handle.read())
            digest.update(b"\0")
    return digest.hexdigest()


#: Alternative folders per content hash (``<hash>``, ``<hash>-1``, ...) tried when one holds a copy that
#: does not match (a copy is never moved or deleted: another process may be importing from it).
_COPY_SLOTS = 4


def _trusted_chain(path: str) -> bool:
    """POSIX: ``path`` and every folder above it are owned by this user or root and writable by no one
    else (a sticky folder such as /tmp excepted above ``path`` itself), so that no other user can put
    files into the copy or swap it. Always True elsewhere (per-user folders there are ACL-protected)."""
    if os.name != "posix":
        return True
    euid = os.geteuid()
    current = os.path.realpath(path)
    first = True
    while True:
        info = os.stat(current)
        if info.st_uid not in (euid, 0):
            return False
        others_write = info.st_mode & (stat.S_IWGRP | stat.S_IWOTH)
        if others_write and (first or not info.st_mode & stat.S_ISVTX):
            return False
        parent = os.path.dirname(current)
        if parent == current:
            return True
        current, first = parent, False


def _private_folder(folder: str) -> bool:
    """POSIX: ``folder`` is this user's, no symbolic link, and closed to everyone else (mode 0700, as
    ``mkdtemp`` makes it), so nothing under it (its ``__pycache__`` included, from which Python and numba
    load compiled files) can have been put there or changed by another user."""
    if os.name != "posix":
        return True
    info = os.lstat(folder)
    return (
        stat.S_ISDIR(info.st_mode)
        and info.st_uid == os.geteuid()
        and not info.st_mode & (stat.S_IRWXG | stat.S_IRWXO)
    )


def _usable_copy(final: str, digest: str) -> str | None:
    """``final/_vm_core`` if it holds exactly the core of ``digest`` and only this user can change it."""
    target = os.path.join(final, CORE_FOLDER)
    if not os.path.isdir(target) or not _private_folder(final) or not _trusted_chain(final):
        return None
    return target if _tree_digest(target) == digest else None


def persistent_core(core_dir: str) -> str | None:
    """A copy of the FMU's core folder ``core_dir`` that outlives the FMU's extraction, or None.

    Hosts unpack an FMU into a new temporary folder for each run (FMPy's ``simulate_fmu`` does), and
    numba's on-disk cache is keyed by the source file's path: run from the unpacked folder, the core
    would be compiled again on every run. With numba in use, the core is therefore copied once to
    ``<cache root>/fmu-core/<content hash>/_vm_core`` (see :func:`_cache_root`) and imported from
    there, so numba's cache beside it serves every later run of any FMU with the same core.

    Guarantees: the returned folder's sources are byte for byte those of ``core_dir`` (checked on every
    call), and on POSIX the copy with its compiled files and every folder above it can be changed by this
    user alone (:func:`_private_folder`, :func:`_trusted_chain`); a copy that fails either check is left
    alone and another slot is used; the copy appears by one rename, so concurrent FMU instances see
    either no copy or a whole one; any failure (a read-only home, a full disk, a folder others can
    write) returns None and the FMU runs its own copy, as without numba (the slave logs a warning: that
    copy is compiled afresh on every run)."""
    if not _numba_wanted():
        return None
    try:
        digest = _tree_digest(core_dir)
        root = _cache_root()
        parent = os.path.join(root, "fmu-core")
        for slot in range(_COPY_SLOTS):
            final = os.path.join(parent, digest[:32] + (f"-{slot}" if slot else ""))
            if os.path.lexists(final):
                found = _usable_copy(final, digest)
                if found is not None:
                    return found
                continue  # another content, a damaged or foreign copy: never touched
            os.makedirs(root, mode=0o700, exist_ok=True)  # the mode applies to the folders made here
            os.makedirs(parent, mode=0o700, exist_ok=True)
            if not _trusted_chain(parent):
                return None
            staging = tempfile.mkdtemp(prefix=digest[:32] + ".new-", dir=parent)  # mode 0700
            try:
                shutil.copytree(
                    core_dir, os.path.join(staging, CORE_FOLDER), ignore=shutil.ignore_patterns("__pycache__")
                )
                os.rename(staging, final)
            except OSError:
                pass  # another instance made this slot first: checked below
            finally:
                shutil.rmtree(staging, ignore_errors=True)
            found = _usable_copy(final, digest)
            if found is not None:
                return found
    except OSError:
        pass
    return None


#: Held while a block's package and core are imported (:meth:`VMMuscleSlave._block_class`).
_IMPORT_LOCK = threading.Lock()


def _import_core(package: str, core_dir: str) -> None:
    """Import the persistent copy ``core_dir`` as ``<package>._vm_core``, the name the block module
    imports.

    numba's cache records the module a compiled function came from by its name and imports that name
    when it loads the function, so the copy is imported once under a name of its own that every FMU
    with this core shares (``_vm_core_<content hash>``), each of its modules included, and
    ``<package>._vm_core[.*]`` are entries for the same module objects."""
    shared = "_vm_core_" + os.path.basename(os.path.dirname(core_dir)).replace("-", "_")
    if shared not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            shared, os.path.join(core_dir, "__init__.py"), submodule_search_locations=[core_dir]
        )
        if spec is None or spec.loader is None:
            raise ImportError(f"cannot import the core copy in {core_dir}")
        module = importlib.util.module_from_spec(spec)
        sys.modules[shared] = module
        try:
            spec.loader.exec_module(module)
            for info in pkgutil.walk_packages(module.__path__, shared + "."):
                importlib.import_module(info.name)
        except BaseException:
            for name in [n for n in sys.modules if n == shared or n.startswith(shared + ".")]:
                del sys.modules[name]
            raise
    alias = f"{package}.{CORE_FOLDER}"
    for name, module in list(sys.modules.items()):
        if name == shared or name.startswith(shared + "."):
            sys.modules[alias + name[len(shared) :]] = module
    setattr(sys.modules[package], CORE_FOLDER, sys.modules[shared])


class VMMuscleSlave(Fmi2Slave):  # type: ignore[misc]  # pythonfmu is untyped
    """Co-simulation wrapper around the exported ``MuscleBlock`` subclass named in ``CONFIG``."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        _release_wrapper_at_exit(self.resources)
        config = CONFIG
        self.description = config["description"]
        self.author = config["author"]
        self.version = config["version"]
        self.default_experiment = DefaultExperiment(start_time=0.0, stop_time=1.0, step_size=config["dt_s"])
        self._block: Any = None  # the exported MuscleBlock, imported at run time
        self._start_time_s = 0.0
        # parameter name -> the message refusing its value (leaving initialisation mode then fails)
        self._refused: dict[str, str] = {}

        # inputs
        self.activation = 0.0
        self.path_length_m = float(config["initial_path_length_m"])
        self.stimulus_pps = 0.0
        self.register_variable(
            Real("activation", causality=Fmi2Causality.input, description="activation U, 0..1 (unit 1)")
        )
        self.register_variable(
            Real(
                "path_length_m",
                causality=Fmi2Causality.input,
                description="musculotendon path length (m)",
            )
        )
        if config["fes"]:
            self.register_variable(
                Real(
                    "stimulus_pps",
                    causality=Fmi2Causality.input,
                    description="FES stimulus frequency (pulses/s)",
                )
            )

        # outputs (row 0 values until initialisation is left)
        self.force_n = 0.0
        self.force_f0 = 0.0
        self.fascicle_length_l0 = 0.0
        self.fascicle_velocity_l0_per_s = 0.0
        for name, text in (
            ("force_n", "tendon force (N)"),
            ("force_f0", "tendon force in units of F0"),
            ("fascicle_length_l0", "fascicle (CE) length in units of L0"),
            ("fascicle_velocity_l0_per_s", "fascicle (CE) velocity in L0/s, positive = lengthening"),
        ):
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=text))
        self.activation_clipped_count = 0
        self.stimulus_clipped_count = 0
        counts = [("activation_clipped_count", "activation inputs outside 0..1 saturated so far (count)")]
        if config["fes"]:
            counts.append(("stimulus_clipped_count", "stimulus inputs outside their range saturated (count)"))
        for name, text in counts:
            self.register_variable(
                Integer(
                    name,
                    causality=Fmi2Causality.output,
                    variability=Fmi2Variability.discrete,
                    description=text,
                )
            )

        # parameters, range-checked by their setters
        self.dt_s = float(config["dt_s"])
        low, high = config["dt_range_s"]
        self.register_variable(
            Real(
                "dt_s",
                causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed,
                description=f"internal integration step of the block (s), independent of the "
                f"communication step; {low:g}..{high:g} s",
                setter=self._range_setter("dt_s", low, high, "s"),
            )
        )
        for name, value, unit, text, low, high in config["parameters"]:
            setattr(self, name, float(value))
            self.register_variable(
                Real(
                    name,
                    causality=Fmi2Causality.parameter,
                    variability=Fmi2Variability.fixed,
                    description=f"{text}; {low:g}..{high:g} {unit}",
                    setter=self._range_setter(name, low, high, unit),
                )
            )
        for name, value, _unit, text in config["constants"]:
            setattr(self, name, float(value))
            self.register_variable(
                Real(
                    name,
                    causality=Fmi2Causality.local,
                    variability=Fmi2Variability.constant,
                    description=text,
                )
            )
        for name, value, text in config["integers"]:
            setattr(self, name, int(value))
            self.register_variable(
                Integer(
                    name,
                    causality=Fmi2Causality.local,
                    variability=Fmi2Variability.constant,
                    description=text,
                )
            )

    # ------------------------------------------------------------------ ranges
    def _range_setter(self, name: str, low: float, high: float, unit: str) -> Callable[[float], None]:
        """fmi2SetReal of a range-checked parameter: a value outside [low, high] (or not finite) is kept
        but logged with status error and remembered, so that leaving initialisation mode fails."""

        def set_value(value: float) -> None:
            value = float(value)
            setattr(self, name, value)
            if math.isfinite(value) and low <= value <= high:
                self._refused.pop(name, None)
                return
            message = (
                f"parameter {name} = {value!r} {unit} is outside its valid range {low:g}..{high:g} {unit}; "
                "the FMU cannot be initialised with it"
            )
            self._refused[name] = message
            self.log(message, Fmi2Status.error)

        return set_value

    @staticmethod
    def _refuse(message: str) -> NoReturn:
        """Raise ``message`` (pythonfmu: status fatal, the message logged through the FMI logger)."""
        raise ValueError(message)

    # ------------------------------------------------------------------ block
    def _block_class(self) -> tuple[ModuleType, Any]:
        """The exported block module and class, imported from the package in this FMU's resources (its
        core from :func:`persistent_core`'s copy when there is one)."""
        folder = self.resources or os.path.dirname(os.path.abspath(__file__))
        if folder not in sys.path:
            sys.path.insert(0, folder)
        package = CONFIG["package"]
        with _IMPORT_LOCK:  # one core import at a time: FMU instances may start on several threads
            importlib.import_module(package)
            if f"{package}.{CORE_FOLDER}" not in sys.modules:
                core = persistent_core(os.path.join(folder, package, CORE_FOLDER))
                if core is None and _numba_wanted():
                    self.log(
                        f"no usable core copy under {os.path.join(_cache_root(), 'fmu-core')} (set "
                        f"{CACHE_ENV} to a folder of your own); the FMU's own core is compiled afresh "
                        "on every run",
                        Fmi2Status.warning,
                    )
                if core is not None:
                    try:
                        _import_core(package, core)
                    except Exception as exc:  # the FMU's own copy then (compiled afresh), with a warning
                        self.log(
                            f"the core copy in {core} could not be imported ({exc!r}); using the FMU's own",
                            Fmi2Status.warning,
                        )
            module = importlib.import_module(f"{package}.{CONFIG['module']}")
        return module, getattr(module, CONFIG["block_class"])

    def _make_block(self) -> Any:
        module, cls = self._block_class()
        changes = {
            name: float(getattr(self, name))
            for name, value, _unit, _text, _low, _high in CONFIG["parameters"]
            if float(getattr(self, name)) != float(value)
        }
        if not changes:
            return cls(dt=self.dt_s)
        params = module.parameters().replace(**changes)
        return module._MuscleBlock(params, dt=self.dt_s)

    def _read_outputs(self) -> None:
        block = self._block
        self.force_n = float(block.force_n)
        self.force_f0 = float(block.force_f0)
        self.fascicle_length_l0 = float(block.fascicle_length_l0)
        self.fascicle_velocity_l0_per_s = float(block.fascicle_velocity_l0_per_s)

    def _inputs(self, time_s: float) -> tuple[float, float, float]:
        """(activation, path, stimulus) set by the host, activation saturated to [0, 1] and the stimulus to
        0..stimulus_max_pps (counted; the first saturation logged as a warning). Non-finite values pass: the
        core refuses them."""
        activation, path = float(self.activation), float(self.path_length_m)
        stimulus = float(self.stimulus_pps)
        if activation < 0.0 or activation > 1.0:
            self.activation_clipped_count += 1
            self._warn_clipped("activation", activation, time_s, "[0, 1]")
            activation = 0.0 if activation < 0.0 else 1.0
        high = float(CONFIG["stimulus_max_pps"])
        if stimulus < 0.0 or stimulus > high:
            self.stimulus_clipped_count += 1
            self._warn_clipped("stimulus_pps", stimulus, time_s, f"0..{high:g} pulses/s")
            stimulus = 0.0 if stimulus < 0.0 else high
        return activation, path, stimulus

    def _warn_clipped(self, name: str, value: float, time_s: float, rule: str) -> None:
        if self.activation_clipped_count + self.stimulus_clipped_count == 1:
            self.log(
                f"{name} = {value!r} at t = {time_s!r} s is outside its range and was saturated to {rule}; "
                "every such input is counted (output activation_clipped_count / stimulus_clipped_count), "
                "this warning is given once",
                Fmi2Status.warning,
            )

    def _run(self, what: str, call: Callable[..., object], *args: object) -> None:
        """``call(*args)`` on the block; a refused input (the core's ValueError, SimulationError among
        them) is raised again with ``what`` (the FMI call and its time) before the core's reason."""
        try:
            call(*args)
        except ValueError as exc:
            self._refuse(f"{what}: {exc}")

    # ------------------------------------------------------------------ FMU state
    # Names of the slave's own values in a state (every FMI variable is saved as well).
    _STATE_EXTRA = ("_start_time_s",)

    def _block_arrays(self) -> dict[str, NDArray[Any]]:
        batch = self._block._batch
        return {
            "mstate": batch.mstate,
            "ustate": batch.ustate,
            "tstate": batch.tstate,
            "activation_clipped": batch._activation_clipped,
            "stimulus_clipped": batch._stimulus_clipped,
        }

    def _capture(self) -> dict[str, Any]:
        """Everything the FMU's future depends on, copied: every variable, the refused parameters and,
        once initialised, the block's state arrays, clock and clipping counts."""
        values = {v.name: getattr(self, v.name) for v in self.vars.values()}
        for name in self._STATE_EXTRA:
            values[name] = getattr(self, name)
        block: dict[str, Any] | None = None
        if self._block is not None:
            batch = self._block._batch
            block = {name: np.array(arr, copy=True) for name, arr in self._block_arrays().items()}
            block["time_s"] = float(batch.time_s)
            block["ready"] = bool(batch._ready)
        return {"values": values, "refused": dict(self._refused), "block": block}

    def _restore(self, state: Mapping[str, Any]) -> None:
        """Put a :meth:`_capture` back (bit for bit); a state that does not fit this FMU is refused."""
        try:
            values = dict(state["values"])
            refused = dict(state["refused"])
            block = state["block"]
        except (KeyError, TypeError) as exc:
            self._refuse(f"fmi2SetFMUstate: not a state of this FMU ({exc!r})")
        names = {v.name for v in self.vars.values()} | set(self._STATE_EXTRA)
        if set(values) != names:
            self._refuse("fmi2SetFMUstate: the state's variables are not this FMU's")
        if block is not None and self._block is None:
            for name in names:  # the block is built from the state's parameter values
                setattr(self, name, values[name])
            try:
                self._block = self._make_block()
            except ValueError as exc:
                self._refuse(f"fmi2SetFMUstate: the state's parameters do not give a valid block: {exc}")
        if block is not None:
            live = self._block_arrays()
            for name, arr in live.items():
                saved = np.asarray(block.get(name))
                if saved.shape != arr.shape or saved.dtype != arr.dtype:
                    self._refuse(f"fmi2SetFMUstate: the state's {name} does not fit this FMU's block")
            for name, arr in live.items():
                np.copyto(arr, block[name])
            batch = self._block._batch
            batch.time_s = float(block["time_s"])
            batch._ready = bool(block["ready"])
        else:
            self._block = None
        for name in names:
            setattr(self, name, values[name])
        self._refused = refused

    def _get_fmu_state(self) -> dict[str, Any]:
        return self._capture()

    def _set_fmu_state(self, state: Mapping[str, Any]) -> None:
        self._restore(state)

    @staticmethod
    def _fmu_state_to_bytes(state: Mapping[str, Any]) -> bytes:
        """JSON; arrays as dtype, shape and base64 of their bytes (exact); floats round-trip (repr)."""

        def encode(obj: object) -> object:
            if isinstance(obj, np.ndarray):
                data = base64.b64encode(np.ascontiguousarray(obj).tobytes()).decode("ascii")
                return {"__ndarray__": data, "dtype": obj.dtype.str, "shape": list(obj.shape)}
            if isinstance(obj, np.generic):
                return obj.item()
            raise TypeError(f"cannot serialise {type(obj).__name__}")

        return json.dumps({"vm_studio_fmu_state": 1, "state": state}, default=encode).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes) -> Any:
        def decode(obj: dict[str, Any]) -> object:
            if "__ndarray__" in obj:
                raw = base64.b64decode(obj["__ndarray__"])
                return np.frombuffer(raw, dtype=np.dtype(obj["dtype"])).reshape(obj["shape"]).copy()
            return obj

        try:
            doc = json.loads(bytes(data).decode("utf-8"), object_hook=decode)
            if doc.get("vm_studio_fmu_state") != 1:
                raise ValueError("not a serialised VM Studio FMU state")
            return doc["state"]
        except (ValueError, TypeError, KeyError, AttributeError) as exc:
            raise ValueError(f"fmi2DeSerializeFMUstate: not a state of this FMU ({exc})") from None

    # ------------------------------------------------------------------ FMI
    def setup_experiment(
        self, start_time: float, stop_time: float | None = None, tolerance: float | None = None
    ) -> None:
        self._start_time_s = float(start_time)

    def exit_initialization_mode(self) -> None:
        if self._refused:
            self._refuse("; ".join(self._refused.values()))
        try:
            self._block = self._make_block()
        except ValueError as exc:
            self._refuse(f"the parameters do not give a valid block: {exc}")
        self.activation_clipped_count = 0
        self.stimulus_clipped_count = 0
        activation, path, stimulus = self._inputs(self._start_time_s)
        self._run("initial inputs", self._block.reset, path, activation, stimulus, self._start_time_s)
        self._read_outputs()

    def _discard(self, message: str, saved: Mapping[str, Any]) -> bool:
        """Refuse this communication step: log ``message`` (status error), put the state back to its
        start (``saved``) and return False (pythonfmu: fmi2Discard)."""
        self._restore(saved)
        self.log(message, Fmi2Status.error)
        return False

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._block is None:  # a host that never entered initialisation mode
            self.exit_initialization_mode()
        h = float(step_size)
        t0 = float(current_time)
        what = f"fmi2DoStep from t = {t0!r} s by {h!r} s"
        saved = self._capture()
        if not (math.isfinite(h) and h > 0.0):
            return self._discard(f"{what}: the communication step must be > 0 s", saved)
        block = self._block
        if not math.isfinite(t0) or abs(t0 - block.time_s) > 1e-9 * max(1.0, abs(block.time_s)):
            return self._discard(f"{what}: the FMU is at t = {block.time_s!r} s", saved)
        activation, path, stimulus = self._inputs(t0)  # the inputs at t0, held over the step
        try:
            if h < float(CONFIG["min_step_s"]):
                block.step(float(CONFIG["min_step_s"]), activation, path, stimulus, hold=True)
            elif h <= self.dt_s / (1.0 - 1e-9):  # one internal step: simulate's arithmetic, without arrays
                block.step(h, activation, path, stimulus, hold=True)
            else:
                # the arithmetic of vm-studio simulate --interpolation hold on the samples (t0, t0 + h)
                times = np.array([t0, t0 + h])
                block.simulate(
                    times,
                    np.array([activation, activation]),
                    np.array([path, path]),
                    np.array([stimulus, stimulus]) if CONFIG["fes"] else None,
                    resume=True,
                    interpolation="hold",
                )
        except ValueError as exc:  # the core's SimulationError among them
            return self._discard(f"{what}: {exc}", saved)
        self._read_outputs()
        return True


# @@CLASS@@ (replaced: the FMU's model class, named after the muscle)
class VMMuscle(VMMuscleSlave):
    """The FMU model class (pythonfmu picks the most derived Fmi2Slave subclass)."""
