"""Hostile-input suite (reliability issue): files, cells and command-line arguments.

Every case asserts the exit code, the one-line message (``vm-studio: error: ...``, for ``export`` lines
starting ``vm-studio export:``, for ``check`` the ``error:``/``warning:`` lines on standard output), that
no traceback is printed and that no file changed: the databases are copied into ``tmp_path`` first and
compared byte for byte afterwards (and the shipped ``databases/`` are checked after every test).

Most cases run in-process through :func:`vm_studio.cli.main`; a representative subset (special files
that could hang, tags that could run code, the hostile export name, range refusals) runs
``python -m vm_studio`` in a subprocess with a timeout, so that a hang fails instead of blocking.

Areas:

- files: bounds of every kind of parameter (fibre-type globals and coefficients, muscle columns, derived
  fascicle Lmax), loader limits (special files, size, long numbers, tags, aliases, duplicate keys,
  nesting, encodings, wrong types, unknown keys, foreign files that must not be quoted);
- command-line arguments: activation / stimulus / path-length / duration / dt / max-rows of ``simulate``,
  length / frequency / lmax of ``fiber-test``, SPEC CSV files, outputs (atomic writing), ``export``;
- cells: :func:`vm_studio.model.schema.parse_value` with the database setters and the fibre-type sheet
  model, and :func:`vm_studio.model.muscles.parse_composition_cell`.

Other hostile areas are covered elsewhere and not repeated here: hostile export names and manifests in
``tests/export/test_hostile_exports.py``; hostile loader text (deep nesting, 400-digit numbers, unit
budgets) in ``tests/model/test_extreme_values.py``; the loader/``check`` fuzz test in
``tests/model/test_fuzz_loaders.py``.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from vm_studio.cli import main
from vm_studio.model import schema, storage
from vm_studio.model.muscles import parse_composition_cell

REPO = Path(__file__).resolve().parent.parent
DATABASES = REPO / "databases"
HUMAN = (DATABASES / "human.yaml").read_text(encoding="utf-8")
ARM = (DATABASES / "human_arm.yaml").read_text(encoding="utf-8")

SUBPROCESS_TIMEOUT_S = 90


# ======================================================================================== helpers
@dataclass
class Run:
    rc: int
    out: str
    err: str


def _digest(folder: Path) -> dict[str, str]:
    return {
        p.name: hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.glob("*.yaml"))
        if p.is_file()
    }


@pytest.fixture(autouse=True)
def _shipped_databases_untouched():
    before = _digest(DATABASES)
    yield
    assert _digest(DATABASES) == before, "a file under databases/ changed"


@pytest.fixture
def ws(tmp_path, monkeypatch):
    """A work folder holding copies of the shipped databases; the current directory during the test."""
    folder = tmp_path / "ws"
    folder.mkdir()
    for p in DATABASES.glob("*.yaml"):
        shutil.copy(p, folder / p.name)
    monkeypatch.chdir(folder)
    return folder


def tree(root: Path) -> dict[str, bytes]:
    """Every regular file under ``root`` with its bytes (FIFOs, devices and links to them skipped)."""
    return {
        str(p.relative_to(root)): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file() and not p.name.startswith(".pytest")
    }


def cli(argv, capsys) -> Run:
    """Run ``vm-studio ARGV`` in-process; argparse refusals (SystemExit) give their exit code."""
    capsys.readouterr()
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 1
    captured = capsys.readouterr()
    return Run(rc, captured.out, captured.err)


def cli_subprocess(argv, cwd: Path) -> Run:
    """Run ``python -m vm_studio ARGV`` in ``cwd``; a hang fails the test."""
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "vm_studio", *[str(a) for a in argv]],
            cwd=cwd,
            capture_output=True,
            text=True,
            timeout=SUBPROCESS_TIMEOUT_S,
            env={**os.environ, "QT_QPA_PLATFORM": "offscreen"},
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"vm-studio {' '.join(map(str, argv))[:200]} hung for {SUBPROCESS_TIMEOUT_S} s")
    return Run(proc.returncode, proc.stdout, proc.stderr)


def assert_one_error(run: Run, *needles: str, rc: int = 2) -> str:
    """Exit code ``rc``, exactly one stderr line ``vm-studio: error: ...`` containing ``needles``, nothing
    on stdout, no traceback. Returns the message."""
    assert "Traceback" not in run.err, run.err
    assert run.rc == rc, (run.rc, run.err[-2000:], run.out[-500:])
    assert run.err.startswith("vm-studio: error: "), run.err[:2000]
    assert run.err.endswith("\n") and run.err.count("\n") == 1, run.err[:2000]
    assert run.out == "", run.out[:500]
    for needle in needles:
        assert needle in run.err, (needle, run.err)
    return run.err


def assert_argparse_error(run: Run, *needles: str) -> None:
    """argparse's refusal: exit 2, usage lines, then one ``vm-studio SUBCOMMAND: error: ...`` line."""
    assert "Traceback" not in run.err, run.err
    assert run.rc == 2, (run.rc, run.err)
    lines = run.err.rstrip("\n").split("\n")
    assert re.match(r"vm-studio( [a-z-]+)?: error: ", lines[-1]), run.err
    assert sum(": error:" in line for line in lines) == 1, run.err
    assert run.out == ""
    for needle in needles:
        assert needle in lines[-1], (needle, run.err)


def check_lines(run: Run, severity: str) -> list[str]:
    """The ``severity:`` lines of ``vm-studio check`` output."""
    return [line for line in run.out.splitlines() if line.startswith(f"{severity}: ")]


def assert_check_error(run: Run, *needles: str) -> str:
    """``check`` found errors: exit 1, an ``error:`` line containing every needle, no stderr."""
    assert "Traceback" not in run.err + run.out
    assert run.rc == 1, (run.rc, run.err, run.out[-2000:])
    assert run.err == ""
    assert re.search(r"\d+ error\(s\), \d+ warning\(s\)\n$", run.out), run.out
    errors = check_lines(run, "error")
    matching = [line for line in errors if all(n in line for n in needles)]
    assert matching, (needles, errors)
    return matching[0]


def set_key(text: str, key: str, value: str, after: str | None = None) -> str:
    """``text`` with the first ``key: ...`` line (after the line containing ``after``) set to ``value``;
    a trailing ``# comment`` is kept."""
    start = 0
    if after is not None:
        start = text.index(after)
    pattern = re.compile(rf"^(\s*{re.escape(key)}:[ ]*)([^#\n]*?)(\s*(#.*)?)$", re.M)
    m = pattern.search(text, start)
    assert m is not None, (key, after)
    return text[: m.start(2)] + value + text[m.end(2) :]


def write(folder: Path, name: str, content: str | bytes) -> Path:
    path = folder / name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    return path


SIM = ["--muscle", "biceps_long", "--duration", "0.02", "--activation", "0.5", "--path-length", "0.38"]
FIB = ["--type", "S", "--duration", "0.01", "--frequency", "1", "--length", "1"]


# ======================================================================================== files: bounds
# (case id, key, new value, the line after which the key is changed (None: first), symbol, value text)
FIBER_BOUND_CASES = [
    ("ct_0", "ct", "0.0", None, "cT", "got 0"),
    ("ct_1e-300", "ct", "1.0e-300", None, "cT", "got 1e-300"),
    ("kt_0", "kt", "0.0", None, "kT", "got 0"),
    ("kt_1e-300", "kt", "1.0e-300", None, "kT", "got 1e-300"),
    ("k1_0", "k1", "0.0", None, "k1", "got 0"),
    ("k1_1e-300", "k1", "1.0e-300", None, "k1", "got 1e-300"),
    (
        "specific_tension_1e308",
        "specific_tension_n_per_cm2",
        "1.0e+308",
        None,
        "Specific tension",
        "got 1e+308",
    ),
    ("sarcomere_length_0", "sarcomere_length_um", "0.0", None, "Optimal sarcomere length", "got 0"),
    ("af_1e308", "af", "1.0e+308", "- name: S\n", "af", "got 1e+308"),
    ("tf2_1e308", "tf2_ms", "1.0e+308", "- name: S\n", "Tf2", "got 1e+308"),
    ("beta_1e308", "beta", "1.0e+308", "- name: S\n", "β", "got 1e+308"),
    ("rank_1e20", "rank", "1.0e+20", "- name: S\n", "Recruitment rank", "got 1e+20"),
    ("rho_0", "rho", "0.0", "- name: S\n", "ρ", "got 0"),
    ("nf0_0", "nf0", "0.0", "- name: S\n", "nf0", "got 0"),
    ("cy_2", "cy", "2.0", "- name: S\n", "cY", "got 2"),
    ("f_half_0", "f_half_pps", "0.0", "- name: S\n", "f0.5", "got 0"),
    ("f_half_negative", "f_half_pps", "-12.0", "- name: S\n", "f0.5", "got -12"),
    ("tl_0", "tl_ms", "0.0", "- name: S\n", "TL", "got 0"),
    ("vmax_positive", "vmax_l0_per_s", "7.88", "- name: S\n", "Vmax", "got 7.88"),
]


def _fiber_case_text(case_id: str) -> tuple[str, tuple[str, ...]]:
    for cid, key, value, after, symbol, got in FIBER_BOUND_CASES:
        if cid == case_id:
            needles = (f"{symbol} must be", got, schema.param(key).bounds_text())
            return set_key(HUMAN, key, value, after), needles
    if case_id == "cv0_minus_2_cv1_0":  # S has cV1 = 0: cV0 + cV1 = -2 leaves V0.5 undefined
        text = set_key(HUMAN, "cv0", "-2.0", "- name: S\n")
        assert "cv1: 0.0" in text[text.index("- name: S\n") :][:2000]
        return text, ("cV0 + cV1 = −2",)
    if case_id == "fmin_above_fmax":
        text = set_key(HUMAN, "fmin_f05", "3.0", "- name: S\n")
        return text, ("fmin (3) must be below fmax (2)",)
    if case_id == "duplicate_type_names":
        return HUMAN.replace("- name: F\n", "- name: S\n"), ("'S' is used by columns",)
    raise KeyError(case_id)


FIBER_CASE_IDS = [c[0] for c in FIBER_BOUND_CASES] + [
    "cv0_minus_2_cv1_0",
    "fmin_above_fmax",
    "duplicate_type_names",
]


@pytest.mark.parametrize("command", ["check", "simulate", "fiber-test"])
@pytest.mark.parametrize("case_id", FIBER_CASE_IDS)
def test_fiber_type_value_out_of_bounds(ws, capsys, case_id, command):
    """A fibre-type database value outside its bounds: ``check`` reports an ``error:`` naming the
    symbol, the value and the range; ``simulate`` and ``fiber-test`` refuse it with one line quoting
    check's message; nothing is written."""
    text, needles = _fiber_case_text(case_id)
    write(ws, "human.yaml", text)  # human_arm.yaml links human.yaml
    before = tree(ws)
    if command == "check":
        line = assert_check_error(cli(["check", "human.yaml"], capsys), *needles)
        assert_check_error(cli(["check", "human_arm.yaml"], capsys), *needles)
        assert len(line) < 600
    elif command == "simulate":
        err = assert_one_error(cli(["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"], capsys))
        assert "validation error" in err
        for needle in needles:
            assert needle in err
    else:
        err = assert_one_error(cli(["fiber-test", "human.yaml", *FIB, "--output", "out.csv"], capsys))
        for needle in needles:
            assert needle in err
    assert tree(ws) == before


# (case id, muscle, key, value, needles of check's error line)
MUSCLE_BOUND_CASES = [
    ("ur_1e-9", "biceps_long", "ur", "1.0e-09", ("Ur must be", "got 1e-09", "[0.01, 1)")),
    ("ur_1", "biceps_long", "ur", "1.0", ("Ur must be", "got 1", "[0.01, 1)")),
    ("l0_1e308", "biceps_long", "l0_cm", "1.0e+308", ("Fascicle L0 must be", "got 1e+308", "[0.01, 100]")),
    ("l0_0", "biceps_long", "l0_cm", "0.0", ("Fascicle L0 must be", "got 0")),
    ("l0t_negative", "biceps_long", "l0t_cm", "-27.23", ("Tendon L0T must be", "got -27.23")),
    ("mass_0", "biceps_long", "mass_g", "0.0", ("Muscle mass must be", "got 0")),
    ("mass_1e308", "biceps_long", "mass_g", "1.0e+308", ("Muscle mass must be", "got 1e+308")),
    (
        "path_lmax_1e308",
        "biceps_long",
        "path_lmax_cm",
        "1.0e+308",
        ("Whole muscle Lmax must be", "got 1e+308"),
    ),
    # fascicle Lmax = (1.0 cm - 0.957 * 1.8 cm) / 2.7 cm < 0: below the hard minimum (> 0)
    ("anconeus_path_below_tendon", "anconeus", "path_lmax_cm", "1.0", ("Fascicle Lmax must be", "too short")),
]


@pytest.mark.parametrize("command", ["check", "simulate"])
@pytest.mark.parametrize("case", MUSCLE_BOUND_CASES, ids=[c[0] for c in MUSCLE_BOUND_CASES])
def test_muscle_value_out_of_bounds(ws, capsys, case, command):
    _, muscle, key, value, needles = case
    write(ws, "human_arm.yaml", set_key(ARM, key, value, f"- name: {muscle}\n"))
    before = tree(ws)
    if command == "check":
        assert_check_error(cli(["check", "human_arm.yaml"], capsys), *needles)
    else:
        argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
        argv[argv.index("biceps_long")] = muscle
        err = assert_one_error(cli(argv, capsys))
        assert "validation error" in err and needles[0] in err
    assert tree(ws) == before


@pytest.mark.parametrize("command", ["check", "simulate"])
def test_duplicate_muscle_names(ws, capsys, command):
    write(ws, "human_arm.yaml", ARM.replace("- name: biceps_short\n", "- name: biceps_long\n"))
    before = tree(ws)
    if command == "check":
        assert_check_error(cli(["check", "human_arm.yaml"], capsys), "'biceps_long' is used by rows 1 and 2")
    else:
        err = assert_one_error(cli(["simulate", "human_arm.yaml", *SIM], capsys))
        assert "is used by rows" in err
    assert tree(ws) == before


def test_composition_naming_an_unknown_type(ws, capsys):
    write(ws, "human_arm.yaml", ARM.replace("      F: {fraction: 0.54", "      X: {fraction: 0.54", 1))
    assert_check_error(cli(["check", "human_arm.yaml"], capsys), "fibre type 'X'", "not in the fibre-type")
    assert "validation error" in assert_one_error(cli(["simulate", "human_arm.yaml", *SIM], capsys))


def test_composition_fraction_of_1e308(ws, capsys):
    """A PCSA fraction of 1e308 gives infinite unit PCSAs: the loader or ``check`` must refuse it (an
    ``error``), and ``simulate`` must refuse it with one line. ``check`` must never pass what
    ``simulate`` refuses."""
    text = ARM.replace("S: {fraction: 0.46, n_units: 5", "S: {fraction: 1.0e+308, n_units: 5", 1)
    write(ws, "human_arm.yaml", text)
    before = tree(ws)
    checked = cli(["check", "human_arm.yaml"], capsys)
    assert "Traceback" not in checked.err + checked.out
    if checked.rc == 2:
        assert_one_error(checked, "human_arm.yaml")
    else:
        assert checked.rc == 1, f"check passes a fraction of 1e308 (exit {checked.rc}):\n{checked.out}"
        assert check_lines(checked, "error")
    assert_one_error(cli(["simulate", "human_arm.yaml", *SIM], capsys))
    assert tree(ws) == before


def test_fascicle_lmax_below_one_l0_is_a_warning_and_still_runs(ws, capsys):
    """Anconeus with a path Lmax of 3 cm: fascicle Lmax 0.47 L0, legal but outside 1-1.6 L0."""
    write(ws, "human_arm.yaml", set_key(ARM, "path_lmax_cm", "3.0", "- name: anconeus\n"))
    run = cli(["check", "human_arm.yaml"], capsys)
    assert run.rc == 0 and run.err == "", (run.rc, run.err, run.out)
    warnings = [w for w in check_lines(run, "warning") if "anconeus" in w and "Fascicle Lmax" in w]
    assert warnings and "physiological range" in warnings[0]
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    argv[argv.index("biceps_long")] = "anconeus"
    argv[argv.index("0.38")] = "0.025"  # inside the reachable range of a 3 cm path
    run = cli(argv, capsys)
    assert run.rc == 0 and run.err == "", run.err
    data = np.loadtxt(ws / "out.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(data))


# ==================================================================================== files: loader limits
def _deep_map(depth: int) -> str:
    return "".join("  " * i + "a:\n" for i in range(depth)) + "  " * depth + "b: 1\n"


def _ship(text: str, *pairs: tuple[str, str]) -> str:
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    return text


# (case id, file name, content, needles of the one error line). The file is checked with `check`.
LOADER_CASES = [
    ("empty_file", "empty.yaml", "", ("empty.yaml", "empty")),
    ("only_a_comment", "comment.yaml", "# nothing here\n", ("comment.yaml", "empty")),
    ("binary_garbage", "garbage.yaml", bytes(range(256)) * 40, ("garbage.yaml", "not UTF-8")),
    ("utf16_file", "utf16.yaml", HUMAN.encode("utf-16"), ("utf16.yaml", "UTF-8")),
    (
        "non_utf8_bytes",
        "latin1.yaml",
        HUMAN.encode("utf-8").replace(b"name: SS", b"name: S\xe9S\xff"),
        ("latin1.yaml", "not UTF-8"),
    ),
    ("nul_bytes", "nul.yaml", HUMAN.replace("name: SS", "name: S\x00S"), ("nul.yaml",)),
    (
        "number_of_5000_digits",
        "digits.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: " + "9" * 5000)),
        ("line 42", "5000 characters"),
    ),
    (
        "float_of_5000_digits",
        "fdigits.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: 0." + "1" * 5000)),
        ("line 42", "5002 characters"),
    ),
    (
        "integer_beyond_float",
        "bigint.yaml",
        _ship(HUMAN, ("rank: 1", "rank: 1" + "0" * 400)),
        ("line 35", "rank", "finite"),
    ),
    ("nan_value", "nan.yaml", _ship(HUMAN, ("omega: 1.12", "omega: .nan")), ("line 42", "omega", "finite")),
    ("inf_value", "inf.yaml", _ship(HUMAN, ("ct: 27.8", "ct: -.inf")), ("ct", "finite")),
    (
        "unknown_key",
        "unknown.yaml",
        _ship(HUMAN, ("      omega: 1.12", "      omgea: 1.12")),
        ("line 42", "omgea", "unknown key"),
    ),
    ("unknown_top_level_key", "unknown2.yaml", HUMAN + "extra: 1\n", ("extra", "unknown key")),
    (
        "duplicate_key",
        "dupkey.yaml",
        _ship(HUMAN, ("      omega: 1.12\n", "      omega: 1.12\n      omega: 2.0\n")),
        ("line 43", "duplicate key"),
    ),
    (
        "list_where_a_number_goes",
        "listnum.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: [1.12, 2]")),
        ("line 42", "omega", "must be a number"),
    ),
    (
        "mapping_where_a_number_goes",
        "mapnum.yaml",
        _ship(HUMAN, ("ct: 27.8", "ct: {value: 27.8}")),
        ("ct", "must be a number"),
    ),
    (
        "mapping_where_text_goes",
        "mapname.yaml",
        _ship(HUMAN, ("name: SS", "name: {first: S, second: S}")),
        ("line 34", "name", "must be text"),
    ),
    (
        "list_where_text_goes",
        "listname.yaml",
        _ship(HUMAN, ("name: SS", "name: [S, S]")),
        ("name", "must be text"),
    ),
    (
        "boolean_where_a_number_goes",
        "bool.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: yes")),
        ("omega", "must be a number"),
    ),
    (
        "text_where_a_number_goes",
        "text.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: wide")),
        ("omega", "must be a number"),
    ),
    (
        "null_where_a_number_goes",
        "null.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega:")),
        ("omega", "must be a number"),
    ),
    ("missing_required_global", "noglobal.yaml", _ship(HUMAN, ("  kt: 0.0047\n", "")), ("kt", "missing")),
    (
        "fiber_types_not_a_list",
        "notlist.yaml",
        HUMAN[: HUMAN.index("fiber_types:")] + "fiber_types: 3\n",
        ("fiber_types must be a list",),
    ),
    ("newer_version", "version.yaml", _ship(HUMAN, ("version: 1", "version: 2")), ("version 2", "newer")),
    ("version_as_text", "version2.yaml", _ship(HUMAN, ("version: 1", "version: one")), ("version",)),
    ("missing_format", "noformat.yaml", _ship(HUMAN, ("format: vm-studio-fiber-types\n", "")), ("format",)),
    ("top_level_list", "list.yaml", "- 1\n- 2\n", ("not a VM Studio file",)),
    ("top_level_scalar", "scalar.yaml", "42\n", ("not a VM Studio file",)),
    ("two_documents", "twodocs.yaml", HUMAN + "---\n" + HUMAN, ("twodocs.yaml",)),
    ("tab_indentation", "tabs.yaml", _ship(HUMAN, ("      omega: 1.12", "\tomega: 1.12")), ("tabs.yaml",)),
    (
        "unclosed_flow_list",
        "unclosed.yaml",
        "format: vm-studio-fiber-types\nversion: 1\nglobals: [1, 2\n",
        ("unclosed.yaml", "line"),
    ),
    (
        "alias_bomb",
        "bomb.yaml",
        "a: &a [x, x, x, x, x, x, x, x, x]\n"
        + "".join(
            f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n"
            for p, c in zip("abcdefgh", "bcdefghi", strict=True)
        ),
        ("alias",),
    ),
    (
        "single_alias",
        "alias.yaml",
        _ship(HUMAN, ("  c1: 23.0", "  c1: &c 23.0"), ("  ct: 27.8", "  ct: *c")),
        ("alias",),
    ),
    ("python_object_tag", "pyobj.yaml", '!!python/object/apply:os.system ["touch PWNED"]\n', ("tag",)),
    (
        "python_tag_inside",
        "pyobj2.yaml",
        _ship(HUMAN, ("omega: 1.12", 'omega: !!python/object/apply:os.system ["touch PWNED"]')),
        ("line 42", "tag"),
    ),
    (
        "python_name_tag",
        "pyname.yaml",
        _ship(HUMAN, ("name: SS", "name: !!python/name:os.system")),
        ("line 34", "tag"),
    ),
    # explicit standard tags on the wrong kind of node, and dates that do not exist (found by the fuzz test)
    ("map_tag_on_a_scalar", "maptag.yaml", _ship(HUMAN, ("omega: 1.12", "omega: !!map x")), ("line 42",)),
    ("map_tag_on_a_list", "maptag2.yaml", _ship(HUMAN, ("omega: 1.12", "omega: !!map [1]")), ("line 42",)),
    ("seq_tag_on_a_scalar", "seqtag.yaml", _ship(HUMAN, ("omega: 1.12", "omega: !!seq x")), ("line 42",)),
    ("int_tag_on_nothing", "inttag.yaml", _ship(HUMAN, ("omega: 1.12", "omega: !!int")), ("line 42",)),
    ("bool_tag_on_text", "booltag.yaml", _ship(HUMAN, ("omega: 1.12", "omega: !!bool x")), ("line 42",)),
    (
        "timestamp_tag_on_text",
        "tstag.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: !!timestamp x")),
        ("line 42",),
    ),
    ("impossible_date", "date.yaml", _ship(HUMAN, ("omega: 1.12", "omega: 2001-13-45")), ("line 42",)),
    (
        "impossible_date_in_comments",
        "date2.yaml",
        _ship(HUMAN, ("comments: |", "comments: 2024-02-30\nx_comments: |")),
        ("line",),
    ),
    ("custom_tag", "custom.yaml", _ship(HUMAN, ("ct: 27.8", "ct: !metres 27.8")), ("tag",)),
    ("binary_tag", "bintag.yaml", _ship(HUMAN, ("name: SS", "name: !!binary aGVsbG8=")), ("name",)),
    ("deep_list_nesting", "deep.yaml", "a: " + "[" * 50000 + "]" * 50000 + "\n", ("nested",)),
    (
        "deep_flow_mapping_nesting",
        "deepflow.yaml",
        "a: " + "{a: " * 50000 + "1" + "}" * 50000 + "\n",
        ("nested",),
    ),
    ("deep_block_mapping_nesting", "deepmap.yaml", _deep_map(1500), ("deepmap.yaml",)),
    (
        "huge_value_line",
        "hugeline.yaml",
        _ship(HUMAN, ("omega: 1.12", "omega: '" + "A" * 2_000_000 + "'")),
        ("omega", "must be a number"),
    ),
    (
        "huge_key_line",
        "hugekey.yaml",
        _ship(HUMAN, ("      omega: 1.12", "      " + "Q" * 2_000_000 + ": 1.12")),
        ("line 42",),
    ),
]


@pytest.mark.parametrize("case", LOADER_CASES, ids=[c[0] for c in LOADER_CASES])
def test_malformed_file_gives_one_error(ws, capsys, case):
    """``check`` of a malformed file: one line naming the file (and the line and field where there is
    one), exit 2, no traceback, quoted values cut short, no file changed and no code run."""
    _, name, content, needles = case
    write(ws, name, content)
    before = tree(ws)
    err = assert_one_error(cli(["check", name], capsys), *needles)
    assert name in err
    assert len(err) < 1200, f"{len(err)} characters: quoted values must be cut (~60 characters)"
    assert "A" * 100 not in err and "Q" * 100 not in err and "9" * 100 not in err
    assert tree(ws) == before
    assert not (ws / "PWNED").exists()


@pytest.mark.parametrize(
    "case",
    [
        (
            "n_units_1e30",
            ("S: {fraction: 0.46, n_units: 5", "S: {fraction: 0.46, n_units: 1.0e+30"),
            ("n_units",),
        ),
        (
            "n_units_fractional",
            ("S: {fraction: 0.46, n_units: 5", "S: {fraction: 0.46, n_units: 2.5"),
            ("n_units", "whole"),
        ),
        ("negative_fraction", ("S: {fraction: 0.46", "S: {fraction: -0.46"), ("fraction", "negative")),
        (
            "unit_pcsa_wrong_length",
            (
                "S: {fraction: 0.46, n_units: 5, method: default}",
                "S: {fraction: 0.46, n_units: 5, method: manual, unit_pcsa: [0.46]}",
            ),
            ("unit_pcsa", "5 values"),
        ),
        (
            "unit_pcsa_text",
            (
                "S: {fraction: 0.46, n_units: 5, method: default}",
                "S: {fraction: 0.46, n_units: 1, method: manual, unit_pcsa: [big]}",
            ),
            ("unit_pcsa[0]",),
        ),
        (
            "unknown_method",
            (
                "S: {fraction: 0.46, n_units: 5, method: default}",
                "S: {fraction: 0.46, n_units: 5, method: random}",
            ),
            ("method",),
        ),
        (
            "composition_not_a_mapping",
            (
                "      S: {fraction: 0.46, n_units: 5, method: default}\n"
                "      F: {fraction: 0.54, n_units: 5, method: default}\n",
                "      - S\n",
            ),
            ("composition",),
        ),
        (
            "muscles_not_a_list",
            (ARM[ARM.index("\nmuscles:\n") :], "\nmuscles: 12\n"),
            ("muscles must be a list",),
        ),
        ("numeric_type_name", ("      S: {fraction: 0.46", "      1: {fraction: 0.46"), ("must be text",)),
        (
            "missing_fiber_database",
            ("fiber_type_database: human.yaml", "fiber_type_database: nowhere.yaml"),
            ("nowhere.yaml", "not found"),
        ),
        (
            "fiber_database_is_a_folder",
            ("fiber_type_database: human.yaml", "fiber_type_database: sub"),
            ("fiber_type_database",),
        ),
        (
            "fiber_database_is_dev_zero",
            ("fiber_type_database: human.yaml", "fiber_type_database: /dev/zero"),
            ("fiber_type_database",),
        ),
        (
            "fiber_database_is_a_muscle_database",
            ("fiber_type_database: human.yaml", "fiber_type_database: feline_hindlimb.yaml"),
            ("vm-studio-muscles",),
        ),
        (
            "fiber_database_is_itself",
            ("fiber_type_database: human.yaml", "fiber_type_database: human_arm.yaml"),
            ("vm-studio-muscles",),
        ),
        (
            "recruitment_mode_unknown",
            ("recruitment_mode: natural", "recruitment_mode: magic"),
            ("recruitment_mode",),
        ),
        ("muscle_name_mapping", ("- name: biceps_long", "- name: {a: 1}"), ("name", "must be text")),
    ],
    ids=lambda c: c[0],
)
@pytest.mark.parametrize("command", ["check", "simulate"])
def test_malformed_muscle_file_gives_one_error(ws, capsys, case, command):
    _, (old, new), needles = case
    (ws / "sub").mkdir()
    write(ws, "human_arm.yaml", _ship(ARM, (old, new)))
    before = tree(ws)
    argv = ["check", "human_arm.yaml"] if command == "check" else ["simulate", "human_arm.yaml", *SIM]
    err = assert_one_error(
        cli(argv, capsys), "human_arm.yaml" if "fiber_database" not in case[0] else "", *needles
    )
    assert len(err) < 1500
    assert tree(ws) == before


def test_file_over_20_mib_is_refused_before_reading(ws, capsys):
    big = ws / "big.yaml"
    with big.open("wb") as handle:  # sparse: 21 MiB of nothing
        handle.truncate(21 * 1024 * 1024)
    assert_one_error(cli(["check", "big.yaml"], capsys), "big.yaml", "20 MB")
    assert_one_error(cli(["simulate", "big.yaml", *SIM], capsys), "big.yaml", "20 MB")
    assert_one_error(cli(["fiber-test", "big.yaml", *FIB], capsys), "big.yaml", "20 MB")


@pytest.mark.timeout(60)
@pytest.mark.parametrize("kind", ["folder", "fifo", "dev_zero", "link_to_dev_zero", "missing"])
@pytest.mark.parametrize("command", ["check", "simulate", "fiber-test"])
def test_database_path_that_is_not_a_regular_file(ws, capsys, kind, command):
    """In-process (a hang is caught by the timeout): a folder, a FIFO, /dev/zero (directly and through a
    symbolic link) and a missing file are refused with a message, never read."""
    if kind == "folder":
        target = ws / "folder.yaml"
        target.mkdir()
    elif kind == "fifo":
        target = ws / "fifo.yaml"
        os.mkfifo(target)
    elif kind == "dev_zero":
        target = Path("/dev/zero")
    elif kind == "link_to_dev_zero":
        target = ws / "zero.yaml"
        target.symlink_to("/dev/zero")
    else:
        target = ws / "missing.yaml"
    before = tree(ws)
    argv = {
        "check": ["check", target],
        "simulate": ["simulate", target, *SIM],
        "fiber-test": ["fiber-test", target, *FIB],
    }
    message = {
        "folder": "folder",
        "fifo": "not a regular file",
        "dev_zero": "not a regular file",
        "link_to_dev_zero": "not a regular file",
        "missing": "not found",
    }[kind]
    assert_one_error(cli(argv[command], capsys), target.name, message)
    assert tree(ws) == before


SECRET = "hunter2-TOP-SECRET"
SECRET_FILES = {
    "plain_text": f"my password is {SECRET}\nand the key is {SECRET}\n",
    "broken_yaml": f"password: {SECRET}\napi_key = '{SECRET}'\n[unclosed {SECRET}\n",
    "mapping_without_format": f"password: {SECRET}\nuser: {SECRET}\n",
    "mapping_with_other_format": f"format: {SECRET}\npassword: {SECRET}\n",
    "list": f"- {SECRET}\n- {SECRET}\n",
    "shell_script": f"#!/bin/sh\nexport TOKEN={SECRET}\n",
    "duplicate_key": f"{SECRET}: 1\n{SECRET}: 2\n",
    "tag": f"!{SECRET} value\n",
    "anchor_and_alias": f"a: &{SECRET} 1\nb: *{SECRET}\n",
    "bad_escape": f'a: "{SECRET} \\q"\n',
}


@pytest.mark.parametrize("kind", sorted(SECRET_FILES))
def test_foreign_file_is_never_quoted(ws, capsys, kind):
    """A muscle database whose ``fiber_type_database`` points at a file of the user's that is not a VM
    Studio document: refused with one line that names the file but quotes nothing of it."""
    write(ws, "secrets.txt", SECRET_FILES[kind])
    write(
        ws,
        "human_arm.yaml",
        _ship(ARM, ("fiber_type_database: human.yaml", "fiber_type_database: secrets.txt")),
    )
    before = tree(ws)
    for argv in (["check", "human_arm.yaml"], ["simulate", "human_arm.yaml", *SIM]):
        err = assert_one_error(cli(argv, capsys), "secrets.txt")
        assert SECRET not in err and "TOP-SECRET" not in err, err
    err = assert_one_error(cli(["check", "secrets.txt"], capsys), "secrets.txt")
    assert SECRET not in err and "TOP-SECRET" not in err, err
    assert tree(ws) == before


# ======================================================================================== CLI arguments
@pytest.mark.parametrize(
    ("options", "needles"),
    [
        (["--activation", "2"], ("--activation must lie in [0, 1]", "got 2")),
        (["--activation", "-0.5"], ("--activation must lie in [0, 1]", "got -0.5")),
        (["--activation", "50"], ("--activation must lie in [0, 1]", "percentage", "got 50")),
        (["--activation", "nan"], ("--activation", "finite")),
        (["--activation", "1e309"], ("--activation", "finite")),
        (["--activation", "abc"], ("--activation", "neither a number nor")),
        (["--stimulus", "1001"], ("--stimulus must lie in [0, 1000]", "got 1001")),
        (["--stimulus", "-1"], ("--stimulus must lie in [0, 1000]", "got -1")),
        (["--path-length", "0"], ("--path-length", "positive")),
        (["--path-length", "-1"], ("--path-length", "positive")),
        (["--path-length", "nan"], ("--path-length", "finite")),
        (["--duration", "1e9"], ("1e+12 output rows", "limit of 10000000")),
        (["--duration", "1e5", "--dt", "1e-3", "--max-rows", "1000"], ("1e+08 output rows", "limit of 1000")),
        (["--duration", "1", "--dt", "1e-9"], ("1e+09 output rows", "limit of 10000000")),
        (["--duration", "1", "--dt", "5e-324"], ("too many output rows",)),
        (["--duration", "1e308", "--dt", "1e-308"], ("too many output rows",)),
        (["--muscle", "nobody"], ("no muscle nobody", "biceps_long")),
        (["--muscle", "x" * 10000 + "\x1b[2J\n"], ("no muscle xxx", "…")),
    ],
    ids=lambda v: "_".join(v)[:40] if isinstance(v, list) else None,
)
def test_simulate_argument_out_of_range(ws, capsys, options, needles):
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    for i in range(0, len(options), 2):
        if options[i] in argv:
            argv[argv.index(options[i]) + 1] = options[i + 1]
        else:
            argv += options[i : i + 2]
    before = tree(ws)
    err = assert_one_error(cli(argv, capsys), *needles)
    assert len(err) < 600 and "\x1b" not in err
    assert tree(ws) == before


@pytest.mark.parametrize(
    "options",
    [
        ["--duration", "0"],
        ["--duration", "-1"],
        ["--duration", "nan"],
        ["--duration", "inf"],
        ["--duration", "one"],
        ["--dt", "0"],
        ["--dt", "-1e-3"],
        ["--max-rows", "0"],
        ["--max-rows", "1e3"],
        ["--scheme", "rk45"],
    ],
    ids=lambda v: "_".join(v),
)
def test_simulate_argument_refused_by_the_parser(ws, capsys, options):
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    if options[0] in argv:
        argv[argv.index(options[0]) + 1] = options[1]
    else:
        argv += options
    before = tree(ws)
    assert_argparse_error(cli(argv, capsys), options[0])
    assert tree(ws) == before


PATH_CASES = ["1e308", "1e-300", "0", "-1", "1e-9", "100", "1e6", "csv_reaching_10_m"]


@pytest.mark.parametrize("path", PATH_CASES)
def test_path_length_outside_the_reachable_range_fails(ws, capsys, path):
    """A path length no musculotendon can reach (1e308 m, 1e-300 m, 0, negative, 1 nm, 100 m, 1000 km, a
    CSV that reaches 10 m after 10 ms) fails with one error line; it must never give non-finite or
    absurd numbers."""
    if path == "csv_reaching_10_m":  # inside the range at first, 10 m at t = 0.01 s
        path = str(write(ws, "path.csv", "time_s,value\n0,0.38\n0.01,10\n"))
    before = tree(ws)
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    argv[argv.index("0.38")] = path
    assert_one_error(cli(argv, capsys), "path")
    assert tree(ws) == before


@pytest.mark.parametrize("path", ["0.001", "0.05", "1.5", "3"])
def test_extreme_path_length_is_finite_or_one_error(ws, capsys, path):
    """Paths well outside biceps_long's usual range: finite output with exit 0, or one error line
    (where the reachable range ends is the core's decision); never nan/inf."""
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    argv[argv.index("0.38")] = path
    run = cli(argv, capsys)
    assert "Traceback" not in run.err
    if run.rc == 0:
        assert run.err == ""
        data = np.loadtxt(ws / "out.csv", delimiter=",", skiprows=1)
        assert np.all(np.isfinite(data)), f"non-finite output for --path-length {path}"
    else:
        assert_one_error(run, "path")
        assert not (ws / "out.csv").exists()


def test_path_shorter_than_the_tendon_gives_a_slack_tendon_or_one_error(ws, capsys):
    """22 cm for biceps_long (tendon 27 cm): either finite output with exit 0 or one error line."""
    argv = ["simulate", "human_arm.yaml", "--muscle", "biceps_long", "--activation", "0.5"]
    argv += ["--path-length", "0.22", "--duration", "0.05", "--output", "out.csv"]
    run = cli(argv, capsys)
    assert "Traceback" not in run.err
    if run.rc == 0:
        assert run.err == ""
        data = np.loadtxt(ws / "out.csv", delimiter=",", skiprows=1)
        assert data.shape == (51, 7) and np.all(np.isfinite(data))
    else:
        assert_one_error(run, "path")
        assert not (ws / "out.csv").exists()


@pytest.mark.parametrize(
    ("options", "needles"),
    [
        (["--length", "1e308"], ("--length must lie in [0.3, 2.5] L0",)),
        (["--length", "0.2"], ("--length must lie in [0.3, 2.5] L0",)),
        (["--length", "2.6"], ("--length must lie in [0.3, 2.5] L0",)),
        (["--length", "-1"], ("--length must lie",)),
        (["--frequency", "101"], ("--frequency must lie in [0, 100]",)),
        (["--frequency", "-1"], ("--frequency must lie in [0, 100]",)),
        (["--frequency", "1e308"], ("--frequency must lie",)),
        (["--lmax", "0.4"], ("--lmax must lie in [0.5, 5] L0", "got 0.4")),
        (["--lmax", "5.1"], ("--lmax must lie in [0.5, 5] L0", "got 5.1")),
        (["--lmax", "1e308"], ("--lmax must lie in [0.5, 5] L0", "got 1e+308")),
        (["--duration", "1e9"], ("output rows", "limit")),
        (["--duration", "1", "--dt", "5e-324"], ("too many output rows",)),
        (["--duration", "10", "--dt", "1e-3", "--max-rows", "100"], ("output rows", "limit of 100")),
        (["--type", "ZZ"], ("no fibre type ZZ", "SS, S, F")),
        (["--type", "\x07" * 5000], ("no fibre type", "…")),
    ],
    ids=lambda v: "_".join(v)[:40] if isinstance(v, list) else None,
)
def test_fiber_test_argument_out_of_range(ws, capsys, options, needles):
    argv = ["fiber-test", "human.yaml", *FIB, "--output", "out.csv"]
    for i in range(0, len(options), 2):
        if options[i] in argv:
            argv[argv.index(options[i]) + 1] = options[i + 1]
        else:
            argv += options[i : i + 2]
    before = tree(ws)
    err = assert_one_error(cli(argv, capsys), *needles)
    assert len(err) < 600 and "\x07" not in err
    assert tree(ws) == before


def test_fiber_test_of_a_muscle_database(ws, capsys):
    assert_one_error(cli(["fiber-test", "human_arm.yaml", *FIB], capsys), "vm-studio-muscles")


SPEC_CSV_CASES = {
    "header_wrong": ("t,v\n0,0.5\n", "time_s,value"),
    "no_rows": ("time_s,value\n", "no data rows"),
    "nan_value": ("time_s,value\n0,nan\n", "finite"),
    "digits_5000": ("time_s,value\n0,1" + "0" * 5000 + "\n", "finite"),
    "decreasing_times": ("time_s,value\n0,0.5\n0.01,0.5\n0.005,0.5\n", "strictly increasing"),
    "text_cell": ("time_s,value\n0,half\n", "expected two numbers"),
    "one_column": ("time_s,value\n0\n", "two columns"),
    "binary": (bytes(range(256)) * 20, "--activation"),
    "value_out_of_range": ("time_s,value\n0,0.5\n0.01,2\n", "--activation must lie in [0, 1]"),
    "nul_byte": ("time_s,value\n0,0.5\x00\n", "--activation"),
    "huge_field": ("time_s,value\n0," + "1" * 200_000 + "\n", "--activation"),
    "quoted_newline": ('time_s,value\n0,"0.5\n0.6"\n', "--activation"),
}


@pytest.mark.parametrize("kind", sorted(SPEC_CSV_CASES))
def test_bad_spec_csv(ws, capsys, kind):
    content, needle = SPEC_CSV_CASES[kind]
    write(ws, "act.csv", content)
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    argv[argv.index("--activation") + 1] = "act.csv"
    before = tree(ws)
    err = assert_one_error(cli(argv, capsys), needle)
    assert len(err) < 600
    assert tree(ws) == before


@pytest.mark.timeout(60)
@pytest.mark.parametrize("kind", ["fifo", "folder", "dev_zero"])
@pytest.mark.parametrize("option", ["--activation", "--path-length", "--length"])
def test_spec_that_is_not_a_regular_file(ws, capsys, kind, option):
    if kind == "fifo":
        spec = ws / "spec.csv"
        os.mkfifo(spec)
    elif kind == "folder":
        spec = ws / "spec.csv"
        spec.mkdir()
    else:
        spec = Path("/dev/zero")
    if option == "--length":
        argv = ["fiber-test", "human.yaml", *FIB, "--output", "out.csv"]
    else:
        argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"]
    argv[argv.index(option) + 1] = str(spec)
    before = tree(ws)
    assert_one_error(cli(argv, capsys), option, "regular")
    assert tree(ws) == before


@pytest.mark.parametrize("target", ["missing_folder/out.csv", "a_folder"])
def test_unwritable_output(ws, capsys, target):
    (ws / "a_folder").mkdir()
    before = tree(ws)
    assert_one_error(cli(["simulate", "human_arm.yaml", *SIM, "--output", target], capsys), "cannot write")
    assert_one_error(cli(["fiber-test", "human.yaml", *FIB, "--output", target], capsys), "cannot write")
    assert tree(ws) == before


def test_output_written_atomically(ws, capsys, monkeypatch):
    """A failure while the CSV is written leaves the previous file under the output name and no partial
    file; a refused run leaves the previous file too."""
    from vm_studio.core import signals

    write(ws, "out.csv", "previous\n")
    before = tree(ws)

    def failing_chunks(*args):
        def pieces():
            yield "time_s,activation\n"
            yield "0.0,0.5\n"
            raise OSError(28, "No space left on device")

        return pieces()

    import vm_studio.cli

    with monkeypatch.context() as patch:
        patch.setattr(signals, "_csv_chunks", failing_chunks)
        patch.setattr(vm_studio.cli, "simulation_csv_chunks", failing_chunks)
        run = cli(["simulate", "human_arm.yaml", *SIM, "--output", "out.csv"], capsys)
    assert_one_error(run, "cannot write", "No space left")
    assert tree(ws) == before and not list(ws.glob(".*partial*"))
    argv = ["simulate", "human_arm.yaml", *SIM, "--output", "out.csv", "--activation", "7"]
    assert_one_error(cli(argv, capsys), "--activation")
    assert tree(ws) == before


def test_export_refuses_special_files_and_invalid_databases(ws, capsys):
    before = tree(ws)
    run = cli(["export", "/dev/zero", "--output", "pkg"], capsys)
    assert (
        run.rc == 2
        and run.err.startswith("vm-studio export: cannot read /dev/zero")
        and run.err.count("\n") == 1
    )
    write(ws, "bad.yaml", set_key(ARM, "ur", "1.0", "- name: biceps_long\n"))
    before = tree(ws)
    run = cli(["export", "bad.yaml", "--output", "pkg"], capsys)
    assert "Traceback" not in run.err and run.rc == 1
    assert run.err.startswith("vm-studio export: ") and "Ur must be" in run.err
    assert tree(ws) == before and not (ws / "pkg").exists()
    run = cli(["export", "human_arm.yaml"], capsys)
    assert run.rc == 2 and run.err.startswith("vm-studio export: error: ") and run.err.count("\n") == 1


# ======================================================================================== subprocesses
SUBPROCESS_CASES = [
    # (case id, prepare(ws) -> None, argv, exit code, needles); exit code 1 = check's validation errors
    ("check_dev_zero", None, ["check", "/dev/zero"], 2, ("not a regular file",)),
    ("simulate_dev_zero", None, ["simulate", "/dev/zero", *SIM], 2, ("not a regular file",)),
    ("fiber_test_dev_zero", None, ["fiber-test", "/dev/zero", *FIB], 2, ("not a regular file",)),
    ("check_fifo", "fifo", ["check", "fifo.yaml"], 2, ("not a regular file",)),
    ("simulate_fifo", "fifo", ["simulate", "fifo.yaml", *SIM], 2, ("not a regular file",)),
    ("check_folder", "folder", ["check", "folder.yaml"], 2, ("folder",)),
    (
        "activation_fifo",
        "fifo",
        ["simulate", "human_arm.yaml", *SIM[:5], "fifo.yaml", *SIM[6:]],
        2,
        ("--activation", "regular"),
    ),
    (
        "path_length_dev_zero",
        None,
        ["simulate", "human_arm.yaml", *SIM[:7], "/dev/zero"],
        2,
        ("--path-length", "regular"),
    ),
    ("check_alias_bomb", "bomb", ["check", "bomb.yaml"], 2, ("alias",)),
    ("check_python_tag", "pytag", ["check", "pytag.yaml"], 2, ("tag",)),
    ("check_5000_digits", "digits", ["check", "digits.yaml"], 2, ("5000 characters",)),
    ("check_binary_garbage", "garbage", ["check", "garbage.yaml"], 2, ("not UTF-8",)),
    ("check_utf16", "utf16", ["check", "utf16.yaml"], 2, ("UTF-8",)),
    ("check_ct_zero", "ct0", ["check", "human.yaml"], 1, ("cT must be",)),
    ("simulate_kt_1e-300", "kt", ["simulate", "human_arm.yaml", *SIM], 2, ("kT must be",)),
    ("fiber_test_k1_zero", "k1", ["fiber-test", "human.yaml", *FIB], 2, ("k1 must be",)),
    ("simulate_ur_1e-9", "ur", ["simulate", "human_arm.yaml", *SIM], 2, ("Ur must be",)),
    (
        "simulate_duration_1e9",
        None,
        ["simulate", "human_arm.yaml", *SIM[:3], "1e9", *SIM[4:]],
        2,
        ("output rows",),
    ),
    (
        "simulate_dt_denormal",
        None,
        ["simulate", "human_arm.yaml", *SIM, "--dt", "5e-324"],
        2,
        ("output rows",),
    ),
    (
        "simulate_activation_2",
        None,
        ["simulate", "human_arm.yaml", *SIM[:5], "2", *SIM[6:]],
        2,
        ("--activation",),
    ),
    ("simulate_path_1e308", None, ["simulate", "human_arm.yaml", *SIM[:7], "1e308"], 2, ("path",)),
    ("fiber_test_length_1e308", None, ["fiber-test", "human.yaml", *FIB[:7], "1e308"], 2, ("--length",)),
    ("check_secret_file", "secret", ["check", "human_arm.yaml"], 2, ("secrets.txt",)),
    ("export_dev_zero", None, ["export", "/dev/zero", "--output", "pkg"], 2, ("cannot read",)),
]


def _prepare(ws: Path, what: str | None) -> None:
    if what is None:
        return
    if what == "fifo":
        os.mkfifo(ws / "fifo.yaml")
    elif what == "folder":
        (ws / "folder.yaml").mkdir()
    elif what == "bomb":
        write(ws, "bomb.yaml", dict((c[0], c[2]) for c in LOADER_CASES)["alias_bomb"])
    elif what == "pytag":
        write(ws, "pytag.yaml", 'format: !!python/object/apply:os.system ["touch PWNED"]\n')
    elif what == "digits":
        write(ws, "digits.yaml", _ship(HUMAN, ("omega: 1.12", "omega: " + "9" * 5000)))
    elif what == "garbage":
        write(ws, "garbage.yaml", os.urandom(4096).replace(b"\n", b"\xff"))
    elif what == "utf16":
        write(ws, "utf16.yaml", HUMAN.encode("utf-16"))
    elif what == "ct0":
        write(ws, "human.yaml", set_key(HUMAN, "ct", "0.0"))
    elif what == "kt":
        write(ws, "human.yaml", set_key(HUMAN, "kt", "1.0e-300"))
    elif what == "k1":
        write(ws, "human.yaml", set_key(HUMAN, "k1", "0.0"))
    elif what == "ur":
        write(ws, "human_arm.yaml", set_key(ARM, "ur", "1.0e-09", "- name: biceps_long\n"))
    elif what == "secret":
        write(ws, "secrets.txt", f"password: {SECRET}\n[{SECRET}\n")
        write(
            ws,
            "human_arm.yaml",
            _ship(ARM, ("fiber_type_database: human.yaml", "fiber_type_database: secrets.txt")),
        )
    else:
        raise KeyError(what)


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=[c[0] for c in SUBPROCESS_CASES])
def test_subprocess_hostile_input(ws, case):
    _, prepare, argv, rc, needles = case
    _prepare(ws, prepare)
    before = tree(ws)
    run = cli_subprocess(argv, ws)
    if argv[0] == "export":
        assert "Traceback" not in run.err and run.rc == rc
        assert run.err.startswith("vm-studio export: ") and run.err.count("\n") == 1
        assert all(n in run.err for n in needles), run.err
    elif rc == 1:
        assert_check_error(run, *needles)
    else:
        assert_one_error(run, *needles, rc=rc)
    assert SECRET not in run.err
    assert tree(ws) == before
    assert not (ws / "PWNED").exists()


def test_subprocess_argparse_refusal(ws):
    run = cli_subprocess(["simulate", "human_arm.yaml", *SIM[:3], "0", *SIM[4:]], ws)
    assert_argparse_error(run, "--duration")


def test_subprocess_path_shorter_than_the_tendon(ws):
    """The issue's case: ``simulate databases/human_arm.yaml --muscle biceps_long --activation 0.5
    --path-length 0.22 --duration 0.05`` prints only finite numbers with exit 0, or one error line."""
    run = cli_subprocess(
        [
            "simulate",
            "human_arm.yaml",
            "--muscle",
            "biceps_long",
            "--activation",
            "0.5",
            "--path-length",
            "0.22",
            "--duration",
            "0.05",
        ],
        ws,
    )
    assert "Traceback" not in run.err
    if run.rc == 0:
        lines = run.out.splitlines()
        assert run.err == "" and len(lines) == 52
        values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
        assert np.all(np.isfinite(values))
    else:
        assert_one_error(run, "path")


def test_subprocess_export_of_a_hostile_muscle_name_runs_no_code(ws):
    """``brachialis\"\"\";__import__("os").system("touch PWNED");\"\"\"`` exports, and the block imports
    and runs, without the text ever being executed (more in tests/export/test_hostile_exports.py)."""
    hostile = 'brachialis""";__import__("os").system("touch PWNED");"""'
    quoted = "'" + hostile.replace("'", "''") + "'"
    write(ws, "human_arm.yaml", ARM.replace("- name: brachialis\n", f"- name: {quoted}\n", 1))
    assert storage.load_muscle_db(ws / "human_arm.yaml").muscle(hostile).name == hostile
    run = cli_subprocess(["export", "human_arm.yaml", "--muscle", hostile, "--output", "pkg"], ws)
    assert run.rc == 0 and "Traceback" not in run.err, run.err
    assert not (ws / "PWNED").exists()
    modules = [p.stem for p in (ws / "pkg").glob("*.py") if not p.name.startswith("_")]
    assert len(modules) == 1, modules
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            f"pkg.{modules[0]}",
            "--duration",
            "0.01",
            "--activation",
            "0.5",
            "--path-length",
            "0.14",
        ],
        cwd=ws,
        capture_output=True,
        text=True,
        timeout=SUBPROCESS_TIMEOUT_S,
        env={**os.environ, "VM_STUDIO_NO_NUMBA": "1"},  # a fresh export has no numba cache (minutes)
    )
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    assert not (ws / "PWNED").exists()


# ======================================================================================== cells
HOSTILE_CELL_TEXTS = {
    "nan": "nan",
    "NaN_spaced": "  NaN ",
    "inf": "inf",
    "minus_infinity": "-Infinity",
    "1e309": "1e309",
    "digits_5000": "9" * 5000,
    "empty": "",
    "blank": "   ",
    "letters": "abc",
    "decimal_comma": "1,5",
    "hex": "0x10",
    "nul": "1\x00",
    "two_numbers": "1 2",
    "expression": "__import__('os').system('touch PWNED')",
}

# (schema key, group, owner): owner "type" = fibre type S of human.yaml, "global", "muscle" = biceps_long
CELL_KEYS = [
    ("omega", None, "type"),
    ("f_half_pps", None, "type"),
    ("rank", None, "type"),
    ("ct", None, "global"),
    ("mass_g", "muscle", "muscle"),
    ("ur", "muscle", "muscle"),
]


def _edit(key: str, group: str | None, owner: str, text: str):
    """Apply a cell edit the way the editors do (parse_value, then the database setter). Returns
    (error, value before, value after)."""
    if owner == "muscle":
        db = storage.load_muscle_db(DATABASES / "human_arm.yaml")
        get = lambda: getattr(db.muscles[0], key)  # noqa: E731
        set_ = lambda v: db.set_value(0, key, v)  # noqa: E731
    else:
        db = storage.load_fiber_db(DATABASES / "human.yaml")
        index = db.type_index("S")
        if owner == "global":
            get = lambda: db.globals[key]  # noqa: E731
            set_ = lambda v: db.set_global(key, v)  # noqa: E731
        else:
            get = lambda: db.types[index][key]  # noqa: E731
            set_ = lambda v: db.set_type_value(index, key, v)  # noqa: E731
    old = get()
    error = None
    try:
        set_(schema.parse_value(key, text, group))
    except ValueError as exc:
        error = exc
    return error, old, get()


@pytest.mark.parametrize("text_id", sorted(HOSTILE_CELL_TEXTS))
@pytest.mark.parametrize("key_group_owner", CELL_KEYS, ids=[k[0] for k in CELL_KEYS])
def test_hostile_cell_text_is_refused(key_group_owner, text_id):
    key, group, owner = key_group_owner
    error, old, new = _edit(key, group, owner, HOSTILE_CELL_TEXTS[text_id])
    symbol = schema.param(key, group).symbol
    assert isinstance(error, ValueError), f"{key} accepted {HOSTILE_CELL_TEXTS[text_id][:40]!r}"
    message = str(error)
    assert symbol in message and "\n" not in message and len(message) < 250, message
    assert "9" * 100 not in message
    assert new == old and type(new) is type(old)


@pytest.mark.parametrize(
    ("key", "group", "owner", "text"),
    [
        ("omega", None, "type", "-1"),
        ("omega", None, "type", "0"),
        ("f_half_pps", None, "type", "-12"),
        ("f_half_pps", None, "type", "1e-400"),  # underflows to 0
        ("rank", None, "type", "2.5"),
        ("rank", None, "type", "1e20"),
        ("rank", None, "type", "-1"),
        ("ct", None, "global", "0"),
        ("kt", None, "global", "1e-300"),
        ("k1", None, "global", "-0.046"),
        ("specific_tension_n_per_cm2", None, "global", "1e308"),
        ("tf2_ms", None, "type", "1e308"),
        ("af", None, "type", "1e308"),
        ("cy", None, "type", "2"),
        ("mass_g", "muscle", "muscle", "-55.7"),
        ("l0_cm", "muscle", "muscle", "1e308"),
        ("path_lmax_cm", "muscle", "muscle", "1e308"),
        ("ur", "muscle", "muscle", "1"),
        ("ur", "muscle", "muscle", "1e-9"),
    ],
)
def test_out_of_bounds_cell_is_refused(key, group, owner, text):
    error, old, new = _edit(key, group, owner, text)
    p = schema.param(key, group)
    assert isinstance(error, ValueError), f"{key} accepted {text!r}"
    assert p.symbol in str(error) and "must be" in str(error)
    assert new == old


@pytest.mark.parametrize(
    "text",
    [
        "nan/5",
        "1e309/5",
        "-0.1/5",
        "0.5/2.5",
        "0.5/-1",
        "0.5/1e30",
        "0.5/abc",
        "0.5",
        "",
        "0.5/5/5",
        "0.5/0",
        "1" * 5000 + "/5",
    ],
)
def test_hostile_composition_cell_is_refused(text):
    with pytest.raises(ValueError) as info:
        parse_composition_cell(text)
    message = str(info.value)
    assert "\n" not in message and len(message) < 400, message[:500]
    assert any(
        word in message for word in ("PCSA fraction", "number of units", "fraction/number", "motor unit")
    )


@pytest.mark.parametrize("text_id", ["nan", "1e309", "digits_5000", "empty", "decimal_comma"])
def test_fiber_sheet_model_refuses_hostile_cell_text(text_id):
    """The fibre-type sheet's direct edit path (no undo handler) refuses the text and keeps the value."""
    pytest.importorskip("PySide6")
    from vm_studio.gui.fiber_table_models import FiberTypeSheetModel, coefficient_rows

    db = storage.load_fiber_db(DATABASES / "human.yaml")
    model = FiberTypeSheetModel(coefficient_rows(), db)
    row = model.row_of("omega")
    column = db.type_index("S")
    old = db.types[column]["omega"]
    with pytest.raises(ValueError, match="ω"):
        model.setData(model.index(row, column), HOSTILE_CELL_TEXTS[text_id])
    assert db.types[column]["omega"] == old
