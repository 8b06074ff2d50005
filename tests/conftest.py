"""Test-wide settings. Qt runs offscreen unless a test asks for a real display (screenshot tests run
their own subprocess under Xvfb)."""

import os
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
os.environ.setdefault("PYQTGRAPH_QT_LIB", "PySide6")


# In CI every test must run: a skip there (a missing optional package, a missing display tool) means
# the CI install is incomplete, so it is reported as a failure instead of passing quietly.
import pytest


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if os.environ.get("CI") == "true" and report.skipped and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped in CI (every test must run there): {reason}"


@pytest.fixture(autouse=True)
def _clear_clipboard_after_gui_tests(request):
    """Empty the clipboard after each test that used Qt: QMimeData left on the offscreen platform's
    clipboard crashes the interpreter when QApplication is torn down at exit (seen as exit code 139)."""
    yield
    if "qtbot" in request.fixturenames:
        import gc

        from PySide6.QtCore import QCoreApplication, QEvent
        from PySide6.QtWidgets import QApplication

        app = QApplication.instance()
        if app is not None:
            app.clipboard().clear()
            # Widgets a test left behind are deleted here, while Qt is in the state the test left: the
            # garbage collector deleting them later, in the middle of an unrelated test of the same
            # worker process, was seen to deadlock in QObject's destructor (a Qt mutex).
            for widget in app.topLevelWidgets():
                widget.close()
                widget.deleteLater()
            QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)
            gc.collect()
            QCoreApplication.sendPostedEvents(None, QEvent.Type.DeferredDelete)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """After a Qt test, once pytest has let go of its fixture values: collect the test's garbage, then
    move what is still alive (modules, caches, the QApplication, module-scoped fixtures) to the permanent
    generation, so that the next test's collections walk only that test's own objects (a full
    collection of the whole heap took ~0.5 s per GUI test). Freezing earlier, in the fixture above,
    would keep every test's window alive for the rest of the run."""
    yield
    if "qtbot" in getattr(item, "fixturenames", ()):
        import gc

        gc.collect()
        gc.freeze()


# Markers by place (registered in pyproject.toml): ``gui`` = Qt widget tests, ``xvfb`` = tests that start
# a real X server, ``numba`` = tests that compile the kernel in a fresh interpreter (cold numba cache),
# ``slow`` = modules that take more than ~15 s on the development machine (``pytest -m "not slow"`` is
# the quick loop; CI runs everything).
_XVFB_MODULES = {"test_screenshots.py", "test_muscle_screenshots.py", "test_help_window.py"}
_NUMBA_MODULES = {
    "test_fmu.py", "test_unit_fast_path.py", "test_auto_error_control.py", "test_input_ranges.py",
    "test_phases_reference.py", "test_input_hold.py", "test_vmath.py", "test_isolation.py",
    "test_fidelity.py",
}  # fmt: skip
_SLOW_MODULES = {
    "test_campaign_regressions.py", "test_accuracy_all_muscles.py", "test_accuracy.py",
    "test_stiff_tendon_impacts.py", "test_auto_error_control.py", "test_fuzz_loaders.py",
    "test_hostile_inputs.py", "test_packaging.py", "test_fmu.py", "test_fidelity.py",
    "test_hostile_exports.py", "test_safe_rebuilds.py", "test_unit_fast_path.py", "test_phases_reference.py",
    "test_input_hold.py", "test_lint.py",
}  # fmt: skip


def pytest_collection_finish(session):
    """Everything imported by the collection (numpy, scipy, numba, Qt, vm_studio, ...) lives for the whole
    run: moved to the permanent generation, so that the garbage collector's full collections during
    the tests walk only what the tests create."""
    import gc

    gc.collect()
    gc.freeze()


# The order in which the xdist workers start the modules (``--dist loadscope --no-loadscope-reorder``: a
# worker that is nearly done takes the next module of this order). A fresh checkout has no numba cache:
# the first worker compiles the kernel (~20 s) while the second runs modules that never call it (the
# lint, layer and type checks first), then finds the cache written. The FMU core (compiled once per
# session cache) is compiled by the first test of test_fmu.py; the other FMU modules run later. Then the
# long modules, so that the run does not end on one; the rest by number of tests.
_FIRST_MODULES = (
    "core/test_campaign_regressions.py",  # compiles the kernel
    "test_lint.py",  # ruff and the import-linter layer contracts: before the tests proper
    "test_types.py",  # mypy --strict
    "export/test_fmu_host_exit.py",  # valgrind on the plain-Python core
    "model/test_fuzz_loaders.py",  # no simulation
    "test_hostile_inputs.py",
    "export/test_fmu.py",
    "export/test_fidelity.py",
    "study/test_fit.py",
    "gui/test_fiber_editor.py",
    "gui/test_muscle_editor.py",
    "core/test_phases_reference.py",
    "study/test_fit_cli.py",
    "core/test_input_hold.py",
    "core/test_auto_error_control.py",
    "export/test_fmu_inputs.py",  # compiles an FMU's own core (the fallback when no copy can be kept)
)
_LAST_MODULES = ("export/test_fmu_standard.py", "export/test_hostile_exports.py")


def _module_order(items):
    """Items reordered by module (see _FIRST_MODULES), each module's own order kept."""
    tests_dir = Path(__file__).resolve().parent
    counts = {}
    for item in items:
        counts[item.path] = counts.get(item.path, 0) + 1

    def key(item):
        path = item.path.resolve()
        name = path.relative_to(tests_dir).as_posix() if path.is_relative_to(tests_dir) else path.as_posix()
        if name in _FIRST_MODULES:
            return (0, _FIRST_MODULES.index(name))
        if name in _LAST_MODULES:
            return (2, _LAST_MODULES.index(name))
        return (1, -counts[item.path])

    items.sort(key=key)  # stable: a module's tests keep their order


def pytest_collection_modifyitems(config, items):
    _module_order(items)
    for item in items:
        path = item.path
        if "gui" in path.parts:
            item.add_marker(pytest.mark.gui)
        if path.name in _XVFB_MODULES:
            item.add_marker(pytest.mark.xvfb)
        if path.name in _NUMBA_MODULES:
            item.add_marker(pytest.mark.numba)
        if path.name in _SLOW_MODULES or "osim" in path.parts:
            item.add_marker(pytest.mark.slow)
