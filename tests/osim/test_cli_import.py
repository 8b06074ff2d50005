"""``vm-studio import-osim``: output, options and clear errors for bad input (file and field named)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vm_studio.model.storage import load_muscle_db

from .conftest import ARM26, HUMAN, HUMAN_ARM

EMPTY_MODEL = """<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="no_muscles">
  </Model>
</OpenSimDocument>
"""


def import_osim(cli, tmp_path, *extra, output="out.yaml"):
    argv = [
        "import-osim",
        str(ARM26),
        "--fiber-types",
        str(HUMAN),
        "--output",
        str(tmp_path / output),
        *extra,
    ]
    return cli(argv)


def one_error(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("vm-studio: error: ")
    return err[0]


def test_cli_writes_a_checked_database(osim_cli, tmp_path, capsys):
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA", "--muscle", "TRIlat") == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines[0].startswith(f"{tmp_path / 'out.yaml'}: 2 muscle(s) of arm26.osim, fibre types ")
    assert lines[0].endswith("/databases/human.yaml")
    assert lines[1].split() == [
        "muscle",
        "L0",
        "cm",
        "L0T",
        "cm",
        "mass",
        "g",
        "PCSA",
        "cm2",
        "F0",
        "N",
        "path",
        "Lmax",
        "cm",
        "fasc.",
        "Lmax",
        "L0",
    ]
    assert lines[2].split() == ["BRA", "8.58", "5.619", "282.4", "31.05", "987.26", "14.74", "1.091"]
    assert lines[3].split()[0] == "TRIlat"
    assert lines[-1].endswith("out.yaml: 0 error(s), 0 warning(s)")
    db = load_muscle_db(tmp_path / "out.yaml")
    assert [m.name for m in db.muscles] == ["BRA", "TRIlat"]
    assert osim_cli(["check", str(tmp_path / "out.yaml")]) == 0


def test_cli_options_reach_the_rows(osim_cli, tmp_path, capsys):
    csv = tmp_path / "comp.csv"
    csv.write_text("muscle,type,fraction,n_units\n# triceps long head\nTRIlong,S,0.35,3\nTRIlong,F,0.65,4\n")
    code = import_osim(
        osim_cli,
        tmp_path,
        "--muscle",
        "TRIlong",
        "--muscle",
        "BRA",
        "--composition",
        str(csv),
        "--pennation",
        "cosine",
        "--tendon-ratio",
        "1",
    )
    assert code == 0
    out = capsys.readouterr().out
    assert "note: not in comp.csv, given the default composition: BRA" in out
    db = load_muscle_db(tmp_path / "out.yaml")
    trilong = db.muscle("TRIlong")
    assert {k: (c.fraction, c.n_units) for k, c in trilong.composition.items()} == {
        "S": (0.35, 3),
        "F": (0.65, 4),
    }
    assert "from comp.csv lines 3, 4" in trilong.comments
    assert trilong.l0_cm == pytest.approx(13.1072, abs=1e-4)
    assert trilong.l0t_cm == 14.3
    assert {k: c.fraction for k, c in db.muscle("BRA").composition.items()} == {"S": 0.5, "F": 0.5}


def test_existing_output_needs_force(osim_cli, tmp_path, capsys):
    (tmp_path / "out.yaml").write_text("keep me\n")
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA") == 2
    assert "exists; use --force to replace it" in one_error(capsys)
    assert (tmp_path / "out.yaml").read_text() == "keep me\n"
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA", "--force") == 0


def test_unknown_muscle(osim_cli, tmp_path, capsys):
    assert import_osim(osim_cli, tmp_path, "--muscle", "DELT1") == 2
    err = one_error(capsys)
    assert "arm26.osim: no muscle 'DELT1' in the model; field: --muscle" in err
    assert "expected: one of TRIlong, TRIlat, TRImed, BIClong, BICshort, BRA" in err
    assert not (tmp_path / "out.yaml").exists()


@pytest.mark.parametrize(
    ("name", "content", "needle"),
    [
        ("model.osim", "", "not an OpenSim model: not readable as XML"),
        ("model.osim", "<Model name='x'/>\n", "not an OpenSim model: the root element is <Model>"),
        ("model.osim", "<OpenSimDocument><Storage/></OpenSimDocument>", "holds <Storage>, not <Model>"),
        ("model.osim", EMPTY_MODEL, "the model has no muscles (no Muscle in its force set); field: ForceSet"),
    ],
)
def test_bad_models(osim_cli, tmp_path, capsys, name, content, needle):
    model = tmp_path / name
    model.write_text(content)
    code = osim_cli(
        ["import-osim", str(model), "--fiber-types", str(HUMAN), "--output", str(tmp_path / "o.yaml")]
    )
    assert code == 2
    err = one_error(capsys)
    assert err.startswith(f"vm-studio: error: {model}")
    assert needle in err
    assert not (tmp_path / "o.yaml").exists()


def test_a_yaml_database_is_not_a_model(osim_cli, tmp_path, capsys):
    code = osim_cli(
        ["import-osim", str(HUMAN_ARM), "--fiber-types", str(HUMAN), "--output", str(tmp_path / "o.yaml")]
    )
    assert code == 2
    assert "human_arm.yaml, line 1: not an OpenSim model: not readable as XML" in one_error(capsys)


def test_missing_model_and_bad_fiber_db(osim_cli, tmp_path, capsys):
    code = osim_cli(["import-osim", str(tmp_path / "nope.osim"), "--fiber-types", str(HUMAN), "-o", "x.yaml"])
    assert code == 2
    assert "nope.osim: file not found" in one_error(capsys)
    code = osim_cli(
        ["import-osim", str(ARM26), "--fiber-types", str(HUMAN_ARM), "-o", str(tmp_path / "x.yaml")]
    )
    assert code == 2
    assert "human_arm.yaml" in one_error(capsys)


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("name,type,fraction\n", "line 1: unexpected header 'name,type,fraction'; field: header"),
        (
            "muscle,type,fraction\nBRA,X,1\n",
            "line 2: fibre type 'X' is not in the fibre-type database; field: type; "
            "expected: one of SS, S, F",
        ),
        ("muscle,type,fraction\nBRA,S,0.5\nBRA,F,half\n", "line 3: fraction 'half' is not a finite number"),
        ("muscle,type,fraction\nBRA,S,1.5\n", "line 2: fraction 1.5 outside (0, 1]"),
        (
            "muscle,type,fraction\nBRA,S,0.5\nBRA,F,0.4\n",
            "line 2: the fractions of muscle 'BRA' add up to 0.9",
        ),
        (
            "muscle,type,fraction\nBRA,S,0.5\nBRA,S,0.5\n",
            "line 3: fibre type 'S' of muscle 'BRA' is already given on line 2",
        ),
        ("muscle,type,fraction,n_units\nBRA,S,1,2.5\n", "line 2: n_units '2.5' is not allowed"),
        ("muscle,type,fraction\nBRA,S\n", "line 2: 2 fields, the header has 3"),
        (
            "muscle,type,fraction\nbrachialis,S,1\n",
            "line 2: muscle 'brachialis' is not among the imported muscles",
        ),
        ("", "no header and no rows"),
    ],
)
def test_bad_composition_csv(osim_cli, tmp_path, capsys, text, needle):
    csv = tmp_path / "comp.csv"
    csv.write_text(text)
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA", "--composition", str(csv)) == 2
    err = one_error(capsys)
    assert f"{csv}, {needle}" in err or f"{csv}: {needle}" in err, err
    assert not (tmp_path / "out.yaml").exists()


@pytest.mark.parametrize(("value", "needle"), [("1.2", "in [0.5, 1]"), ("x", "expected a number")])
def test_bad_tendon_ratio_is_a_usage_error(osim_cli, tmp_path, capsys, value, needle):
    with pytest.raises(SystemExit) as info:
        import_osim(osim_cli, tmp_path, "--tendon-ratio", value)
    assert info.value.code == 2
    assert needle in capsys.readouterr().err


def test_without_opensim_the_error_says_how_to_install(osim_cli, tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "opensim", None)  # "import opensim" now raises ImportError
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA") == 2
    assert (
        one_error(capsys) == "vm-studio: error: OpenSim import needs the opensim package: pip install opensim"
    )


def test_vm_studio_osim_imports_without_opensim():
    code = (
        "import sys; sys.modules['opensim'] = None\n"
        "import vm_studio.osim, vm_studio.osim.cli_osim, vm_studio.osim.path_lmax\n"
        "from vm_studio.osim import OpenSimUnavailableError, path_length_from_motion\n"
        "try:\n    path_length_from_motion('m.osim', 'm.mot', 'BRA')\n"
        "except OpenSimUnavailableError as exc:\n    print(exc)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "OpenSim import needs the opensim package: pip install opensim"


def test_missing_output_folder_is_named(osim_cli, tmp_path, capsys):
    assert import_osim(osim_cli, tmp_path, "--muscle", "BRA", output="no/such/out.yaml") == 2
    assert one_error(capsys) == (
        f"vm-studio: error: cannot write {tmp_path / 'no/such/out.yaml'}: the folder {tmp_path / 'no/such'} "
        "does not exist"
    )
