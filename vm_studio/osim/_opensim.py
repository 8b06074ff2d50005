"""Access to the optional ``opensim`` package: lazy import, quiet logging, checked model loading.

Nothing here imports ``opensim`` at module level, so :mod:`vm_studio.osim` imports without it; the first
function that needs OpenSim raises :class:`OpenSimUnavailableError` with the install hint instead.
"""

from __future__ import annotations

import stat
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

from vm_studio.model.errors import VMFileError

INSTALL_HINT = "OpenSim import needs the opensim package: pip install opensim"
MAX_MODEL_BYTES = 200 * 1024 * 1024
"""Model and motion files larger than this (200 MiB) are refused before OpenSim reads them."""


class OpenSimUnavailableError(ImportError, ValueError):
    """The ``opensim`` package is not installed. A ValueError too, so that the ``vm-studio`` command
    line reports it as one ``vm-studio: error: ...`` line."""


def require_opensim() -> Any:
    """The ``opensim`` module; :class:`OpenSimUnavailableError` (message :data:`INSTALL_HINT`) if absent."""
    try:
        import opensim
    except ImportError as exc:
        raise OpenSimUnavailableError(INSTALL_HINT) from exc
    return opensim


def quiet_opensim(osim: Any) -> None:
    """Lower OpenSim's log level from its default ``Info`` to ``Error`` (models whose mesh files are
    absent log one warning per mesh, and OpenSim prints to standard output). A level the caller has
    chosen (anything but ``Info``) is left alone. The change lasts for the process: restoring ``Info``
    would itself print a line."""
    try:
        if osim.Logger.getLevelString().lower() == "info":
            osim.Logger.setLevelString("error")
    except Exception:  # an OpenSim without the Logger API: leave logging alone
        pass


def check_regular_file(path: str | Path, what: str) -> Path:
    """``path`` as a Path after checking that it is an existing regular file of sane size.

    Raises
    ------
    VMFileError
        Naming the file and what was expected (``what``, e.g. ``"an OpenSim model (.osim)"``).
    """
    p = Path(path)
    try:
        info = p.stat()
    except FileNotFoundError:
        raise VMFileError("file not found", p, expected=what) from None
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", p, expected=what) from None
    if stat.S_ISDIR(info.st_mode):
        raise VMFileError("this is a folder, not a file", p, expected=what)
    if not stat.S_ISREG(info.st_mode):
        raise VMFileError("not a regular file (a device, pipe or socket)", p, expected=what)
    if info.st_size > MAX_MODEL_BYTES:
        raise VMFileError(
            f"file is {info.st_size / (1024 * 1024):.1f} MB, larger than the "
            f"{MAX_MODEL_BYTES // (1024 * 1024)} MB limit",
            p,
            expected=what,
        )
    return p


def check_osim_document(path: str | Path) -> Path:
    """Check that ``path`` is an XML file whose root is ``<OpenSimDocument>`` holding a ``<Model>``.

    Only the first two elements are parsed (OpenSim itself reads the whole file afterwards).

    Raises
    ------
    VMFileError
        For a missing file, a file that is not XML, or XML that is not an OpenSim model.
    """
    what = "an OpenSim model file (.osim: XML with <OpenSimDocument><Model ...>)"
    p = check_regular_file(path, what)
    tags: list[str] = []
    try:
        for _event, element in ET.iterparse(p, events=("start",)):
            tags.append(element.tag)
            if len(tags) == 2:
                break
    except ET.ParseError as exc:
        line = exc.position[0]
        raise VMFileError(
            f"not an OpenSim model: not readable as XML ({exc})", p, line, expected=what
        ) from None
    except OSError as exc:
        raise VMFileError(f"cannot read the file: {exc.strerror or exc}", p, expected=what) from None
    if not tags or tags[0] != "OpenSimDocument":
        found = f"<{tags[0]}>" if tags else "no element"
        raise VMFileError(f"not an OpenSim model: the root element is {found}", p, expected=what)
    if len(tags) < 2 or tags[1] != "Model":
        found = f"<{tags[1]}>" if len(tags) > 1 else "nothing"
        raise VMFileError(
            f"not an OpenSim model: <OpenSimDocument> holds {found}, not <Model>", p, expected=what
        )
    return p


def _opensim_message(exc: BaseException) -> str:
    """The useful part of an OpenSim exception text (the SWIG prefix and C++ locations removed)."""
    text = str(exc)
    for marker in ("std::exception in ", "SimTK Exception thrown at "):
        if text.startswith(marker):
            text = text.split(": ", 1)[-1]
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith("Thrown at")]
    return " ".join(lines)[:300] or type(exc).__name__


def load_model(path: str | Path) -> tuple[Any, Any, Any]:
    """Load an OpenSim model and initialise its system.

    Returns
    -------
    (opensim module, Model, State)
        The state is the model's default state (every coordinate at its default value).

    Raises
    ------
    OpenSimUnavailableError
        Without the ``opensim`` package.
    VMFileError
        For a file that is not an OpenSim model or that OpenSim cannot build a system from.
    """
    osim = require_opensim()
    p = check_osim_document(path)
    quiet_opensim(osim)
    try:
        model = osim.Model(str(p))
        state = model.initSystem()
    except Exception as exc:  # OpenSim raises RuntimeError with the C++ message
        raise VMFileError(
            f"OpenSim cannot load this model: {_opensim_message(exc)}", p, expected="a valid OpenSim model"
        ) from None
    return osim, model, state


def coordinate_kind(osim: Any, coordinate: Any) -> str:
    """``"rotational"`` (value in rad), ``"translational"`` (m) or ``"coupled"`` (model units)."""
    kind = coordinate.getMotionType()
    if kind == osim.Coordinate.Rotational:
        return "rotational"
    if kind == osim.Coordinate.Translational:
        return "translational"
    return "coupled"


def muscle_names(model: Any) -> list[str]:
    """Names of the model's muscles (every ``Muscle`` subclass of its force set), in model order."""
    muscles = model.getMuscles()
    return [muscles.get(i).getName() for i in range(muscles.getSize())]
