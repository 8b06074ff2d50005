"""The wheel is complete: built from this checkout, installed into a fresh virtual environment (no
checkout on the path, run from another folder), it finds its shipped databases and help pages as package
data, and its command line and GUI work with them.

The venv holds only the wheel; its dependencies are the ones this interpreter already has (its
site-packages is put on the venv's path as a plain directory, so an editable install of this checkout
there is not active). The wheel's metadata is checked to declare every dependency of pyproject.toml,
and the command line and the GUI to import nothing from any other distribution (this interpreter also
holds every extra: an undeclared import would be found there).
"""

from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import textwrap
import tomllib
import zipfile
from pathlib import Path

import pytest

import vm_studio

REPO = Path(__file__).resolve().parents[1]


#: What the wheel is not built from: build products, environments, caches and version control.
_NOT_SOURCES = ("build", "dist", "*.egg-info", ".git", ".venv", "__pycache__", ".pytest_cache", "*.nb[ic]")


def _run(argv, cwd, env=None, timeout=600):
    return subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """(python, vm-studio, work folder) of a venv holding only the wheel and its dependencies."""
    root = tmp_path_factory.mktemp("wheel")
    dist = root / "dist"
    # built from a copy without the checkout's build/ folder, whose stale files setuptools would reuse
    source = root / "source"
    shutil.copytree(REPO, source, ignore=shutil.ignore_patterns(*_NOT_SOURCES))
    built = _run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            str(dist),
            str(source),
        ],
        cwd=root,
    )
    if built.returncode != 0:  # no setuptools>=77 in this interpreter: build it isolated
        built = _run(
            [sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", str(dist), str(source)], cwd=root
        )
    assert built.returncode == 0, built.stderr[-3000:]
    (wheel,) = dist.glob("vm_studio-*.whl")
    with zipfile.ZipFile(wheel) as archive:
        modules = {n for n in archive.namelist() if n.startswith("vm_studio/") and n.endswith(".py")}
    assert modules == {p.relative_to(REPO).as_posix() for p in (REPO / "vm_studio").rglob("*.py")}
    env_dir = root / "venv"
    made = _run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], cwd=root)
    assert made.returncode == 0, made.stderr
    python = env_dir / "bin" / "python"
    purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], cwd=root)
    # a .pth line is a plain path: the .pth files in those folders (an editable install) are not run
    (Path(purelib.stdout.strip()) / "_dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    installed = _run(
        [str(python), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(wheel)], cwd=root
    )
    assert installed.returncode == 0, installed.stderr[-3000:]
    work = root / "elsewhere"
    work.mkdir()
    return python, env_dir / "bin" / "vm-studio", work


def _env():
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["QT_QPA_PLATFORM"] = "offscreen"
    env["VM_STUDIO_NO_NUMBA"] = "1"  # the plain-Python core (bit-identical): no cold compile here
    return env


def test_version(venv):
    _, cli, work = venv
    result = _run([str(cli), "--version"], cwd=work, env=_env())
    assert result.returncode == 0 and result.stdout.strip() == f"vm-studio {vm_studio.__version__}"


def test_the_wheel_declares_every_dependency(venv):
    python, _, work = venv
    code = "import importlib.metadata as m, json; print(json.dumps(m.requires('vm-studio')))"
    result = _run([str(python), "-c", code], cwd=work, env=_env())
    assert result.returncode == 0, result.stderr
    declared = {r for r in json.loads(result.stdout) if "extra ==" not in r}
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    assert declared == set(project["dependencies"]) and declared


_IMPORTS = textwrap.dedent(
    """
    import importlib.metadata as md, json, re, sys
    def closure(requirement, seen):
        name = re.split(r"[\\s<>=!~;\\[(]", requirement.strip(), maxsplit=1)[0].lower().replace("_", "-")
        if name in seen:
            return
        seen.add(name)
        try:
            requires = md.requires(name) or []
        except md.PackageNotFoundError:
            return
        for r in requires:
            if "extra ==" not in r:
                closure(r, seen)
    allowed = set()
    closure("vm-studio", allowed)
    from vm_studio import cli
    from vm_studio.data import databases_dir
    db = str(databases_dir() / "human_arm.yaml")
    assert cli.main(["check", db]) == 0
    assert cli.main(["simulate", db, "--muscle", "brachialis", "--duration", "0.05", "--activation", "0.5",
                     "--path-length", "0.13", "--output", "out.csv"]) == 0
    from vm_studio.gui.app import application
    from vm_studio.gui.main_window import MainWindow
    app = application()
    window = MainWindow()
    window.open_initial(None, None)
    owners = md.packages_distributions()
    foreign = {}
    for module in list(sys.modules):
        top = module.split(".")[0]
        found = [d.lower().replace("_", "-") for d in owners.get(top, [])]
        if top != "vm_studio" and found and not any(d in allowed for d in found):
            foreign[top] = found
    print("RESULT " + json.dumps({"foreign": foreign, "allowed": sorted(allowed)}))
    """
)


def test_the_command_line_and_the_gui_import_only_declared_dependencies(venv):
    """With every extra of the test environment on the path, the CLI and the GUI on the shipped databases
    import nothing from a distribution outside the wheel's declared requirements and theirs."""
    python, _, work = venv
    result = _run([str(python), "-c", _IMPORTS], cwd=work, env=_env())
    assert result.returncode == 0, result.stderr[-3000:]
    found = json.loads(next(x for x in result.stdout.splitlines() if x.startswith("RESULT "))[7:])
    assert {"numpy", "scipy", "pyside6-essentials", "pyqtgraph", "pyyaml"} <= set(found["allowed"])
    assert found["foreign"] == {}, found["foreign"]


def test_package_data_is_in_the_wheel_not_the_checkout(venv):
    python, _, work = venv
    code = textwrap.dedent(
        """
        import json, vm_studio
        from vm_studio.data import databases_dir, help_dir
        print(json.dumps({
            "package": vm_studio.__file__,
            "databases": sorted(p.name for p in databases_dir().iterdir()),
            "databases_dir": str(databases_dir()),
            "help": sorted(p.name for p in help_dir().iterdir()),
        }))
        """
    )
    result = _run([str(python), "-c", code], cwd=work, env=_env())
    assert result.returncode == 0, result.stderr
    found = json.loads(result.stdout)
    assert str(REPO) not in found["package"] and str(REPO) not in found["databases_dir"]
    assert found["databases"] == sorted(p.name for p in (REPO / "databases").glob("*.yaml"))
    assert found["help"] == sorted(p.name for p in (REPO / "resources" / "help").glob("*.md"))


def test_check_and_simulate_on_the_shipped_databases(venv):
    python, cli, work = venv
    where = _run(
        [str(python), "-c", "from vm_studio.data import databases_dir; print(databases_dir())"],
        cwd=work,
        env=_env(),
    )
    databases = Path(where.stdout.strip())
    checked = _run([str(cli), "check", str(databases / "human_arm.yaml")], cwd=work, env=_env())
    assert checked.returncode == 0 and "0 error(s)" in checked.stdout, checked.stderr
    out = work / "brachialis.csv"
    simulated = _run(
        [str(cli), "simulate", str(databases / "human_arm.yaml"), "--muscle", "brachialis"]
        + ["--duration", "0.2", "--activation", "0.5", "--path-length", "0.13", "--output", str(out)],
        cwd=work,
        env=_env(),
    )
    assert simulated.returncode == 0, simulated.stderr
    rows = out.read_text().splitlines()
    assert len(rows) == 202 and rows[0].startswith("time_s,activation,path_length_m,force_N")
    assert float(rows[-1].split(",")[3]) > 10.0  # half activation of brachialis: tens of N


def test_gui_opens_the_default_databases_and_the_help(venv):
    python, _, work = venv
    code = textwrap.dedent(
        """
        import json
        from vm_studio.gui.app import application
        from vm_studio.gui.main_window import MainWindow
        app = application()
        window = MainWindow()
        window.open_initial(None, None)
        viewer = window.open_help("parameters.md")
        print(json.dumps({
            "types": [t.name for t in window.fiber_document.db.types if t.name],
            "muscles": len(window.muscle_document.db.muscles),
            "help": viewer.current_page,
            "help_text": len(viewer.findChild(__import__("PySide6.QtWidgets").QtWidgets.QTextBrowser)
                             .toPlainText()),
        }))
        """
    )
    result = _run([str(python), "-c", code], cwd=work, env=_env())
    assert result.returncode == 0, result.stderr[-3000:]
    found = json.loads(result.stdout.strip().splitlines()[-1])
    assert found["types"] == ["SS", "S", "F"]
    assert found["muscles"] >= 5
    assert found["help"] == "parameters.md" and found["help_text"] > 2000


def test_no_display_is_one_clear_line(venv):
    _, cli, work = venv
    env = {k: v for k, v in _env().items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    result = _run([str(cli)], cwd=work, env=env)
    assert result.returncode == 2
    assert result.stderr.startswith("vm-studio: error: no display") and result.stderr.count("\n") == 1


def test_version_is_the_project_version():
    text = (REPO / "pyproject.toml").read_text()
    assert f'version = "{vm_studio.__version__}"' in text
