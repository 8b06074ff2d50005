"""Run screenshot programs under Xvfb with everything that is not part of the picture pinned.

The approved screenshots (``tests/data/approved_images``) must come out the same on every machine and
every run, so each subprocess gets: the font (DejaVu Sans 9 pt, Debian ``fonts-dejavu-core``, which
``.ci/run`` installs), the C locale (decimal points), the Fusion style without a desktop platform theme
(whose palette and fonts follow the developer's desktop), 96 dpi, the shipped databases at a fixed path
(the status bar names it), status messages that stay until replaced (a timed one would be shown or not
depending on the machine's speed), the font rendering (anti-aliasing and hinting, over any user
configuration) and a run clock that reports 0.01 s for every run.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

#: Where the screenshot runs find the shipped databases: a fixed folder (a copy made by the fixture), so
#: the status bar's "Opened <path>" reads the same on every machine and checkout.
PINNED_DATABASES = Path("/tmp/vm-studio-shots/databases")

#: Run in each subprocess before the screenshots: everything that is not part of the picture is fixed.
PINNED = f"""
import itertools, sys
from pathlib import Path

import vm_studio.data

vm_studio.data.databases_dir = lambda: Path({str(PINNED_DATABASES)!r})
"""
PINNED += """
from PySide6.QtGui import QFont, QFontInfo
from PySide6.QtWidgets import QStatusBar

from vm_studio.gui.app import application

app = application()
app.setFont(QFont("DejaVu Sans", 9))
family = QFontInfo(app.font()).family()
if family != "DejaVu Sans":
    sys.exit(f"the approved screenshots use DejaVu Sans (Debian: fonts-dejavu-core); here: {family!r}")

# status messages stay until replaced: whether a timed one is still shown would depend on the speed
_show_message = QStatusBar.showMessage
QStatusBar.showMessage = lambda bar, text, timeout=0: _show_message(bar, text, 0)

from vm_studio.model import run_traces

_run_muscle = run_traces.run_muscle


def _run_muscle_on_a_fixed_clock(params, request, progress=None, clock=None):
    ticks = itertools.count(0.0, 0.01)  # every run reports "in 0.01 s"
    return _run_muscle(params, request, progress, clock=lambda: next(ticks))


run_traces.run_muscle = _run_muscle_on_a_fixed_clock
"""


#: Font rendering of the screenshot runs: the system's configuration (which finds the fonts) with the
#: rendering options the approved images were made with forced last, over any user configuration
#: (Debian's defaults: grey-scale anti-aliasing, slight hinting, no sub-pixel colours).
PINNED_FONTCONFIG = PINNED_DATABASES.parent / "fonts.conf"
FONTCONFIG = """<?xml version="1.0"?>
<!DOCTYPE fontconfig SYSTEM "urn:fontconfig:fonts.dtd">
<fontconfig>
  <include ignore_missing="yes">/etc/fonts/fonts.conf</include>
  <match target="font">
    <edit name="antialias" mode="assign"><bool>true</bool></edit>
    <edit name="hinting" mode="assign"><bool>true</bool></edit>
    <edit name="hintstyle" mode="assign"><const>hintslight</const></edit>
    <edit name="autohint" mode="assign"><bool>false</bool></edit>
    <edit name="rgba" mode="assign"><const>none</const></edit>
    <edit name="lcdfilter" mode="assign"><const>lcddefault</const></edit>
    <edit name="embolden" mode="assign"><bool>false</bool></edit>
  </match>
</fontconfig>
"""


def _write_atomically(path: Path, write) -> None:
    partial = path.with_name(f".{path.name}.{os.getpid()}")
    write(partial)
    os.replace(partial, path)


def pin_inputs() -> None:
    """Copy the shipped databases into :data:`PINNED_DATABASES` and write :data:`PINNED_FONTCONFIG`
    (each file replaced atomically, so concurrent runs never read a half-written one)."""
    from vm_studio.data import databases_dir

    PINNED_DATABASES.mkdir(parents=True, exist_ok=True)
    for source in databases_dir().glob("*.yaml"):
        _write_atomically(PINNED_DATABASES / source.name, lambda path, s=source: shutil.copyfile(s, path))
    _write_atomically(PINNED_FONTCONFIG, lambda path: path.write_text(FONTCONFIG, encoding="utf-8"))


def xvfb_run() -> str:
    """The xvfb-run executable (skips the test when missing, fails it on CI)."""
    found = shutil.which("xvfb-run")
    if found is None:
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail("xvfb-run is not installed: the screenshot tests need it on CI (apt install xvfb)")
        pytest.skip("xvfb-run is not installed (install xvfb to run the screenshot tests)")
    return found


def pinned_environment() -> dict[str, str]:
    """The environment of a screenshot subprocess: a real X display, the C locale, the Fusion style, no
    desktop platform theme (its palette and fonts would follow the developer's desktop), 96 dpi and the
    font rendering of :data:`PINNED_FONTCONFIG`."""
    env = {
        key: value
        for key, value in os.environ.items()
        if not key.startswith(("QT_", "LC_", "XDG_CURRENT", "DESKTOP_SESSION", "GNOME_", "KDE_"))
    }
    env.update(
        QT_QPA_PLATFORM="xcb",
        QT_QPA_PLATFORMTHEME="generic",
        QT_STYLE_OVERRIDE="Fusion",
        QT_SCALE_FACTOR="1",
        QT_ENABLE_HIGHDPI_SCALING="0",
        QT_FONT_DPI="96",
        PYQTGRAPH_QT_LIB="PySide6",
        LANG="C.UTF-8",
        LC_ALL="C.UTF-8",
        FONTCONFIG_FILE=str(PINNED_FONTCONFIG),
    )
    return env


def render_in_parallel(xvfb: str, jobs: list[tuple[str, list[str]]], timeout_s: float = 240) -> None:
    """Run each ``(code, args)`` as ``python -c PINNED + code args`` under its own Xvfb server, all at
    once; fails with the output of any that did not succeed."""
    procs = [
        subprocess.Popen(
            [xvfb, "-a", "-s", "-screen 0 1920x1200x24", sys.executable, "-c", PINNED + code, *args],
            env=pinned_environment(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for code, args in jobs
    ]
    failures = []
    for proc, (_code, args) in zip(procs, jobs, strict=True):
        try:
            stdout, stderr = proc.communicate(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            stdout, stderr = proc.communicate()
        if proc.returncode != 0:
            failures.append(f"screenshot run {args} failed ({proc.returncode}):\n{stdout}\n{stderr}")
    assert not failures, "\n".join(failures)
