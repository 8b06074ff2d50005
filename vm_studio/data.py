"""Where the shipped databases and help pages are.

In an installed wheel they are package data, the data packages ``vm_studio.databases`` and
``vm_studio.help``, found through the import system (:func:`importlib.util.find_spec`; real folders,
so the editors can open and browse them). In a source checkout (and an editable install of it) they are the
repository's top-level ``databases/`` and ``resources/help/`` folders, which are the single source the
wheel is built from (``pyproject.toml`` maps them into the package).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

__all__ = ["databases_dir", "help_dir"]

_CHECKOUT = Path(__file__).resolve().parent.parent


def _package_dir(package: str, checkout_folder: Path) -> Path:
    """The folder of the data package ``package`` (a namespace package: the data folders hold no
    ``__init__.py``), or ``checkout_folder`` when the package is not installed."""
    try:
        spec = importlib.util.find_spec(package)
    except ModuleNotFoundError:
        spec = None
    for location in (spec.submodule_search_locations or []) if spec is not None else []:
        folder = Path(location)
        if folder.is_dir():
            return folder
    return checkout_folder


def databases_dir() -> Path:
    """The folder of the shipped fibre-type and muscle databases (``human.yaml``, ``human_arm.yaml``...)."""
    return _package_dir("vm_studio.databases", _CHECKOUT / "databases")


def help_dir() -> Path:
    """The folder of the help pages (Markdown)."""
    return _package_dir("vm_studio.help", _CHECKOUT / "resources" / "help")
