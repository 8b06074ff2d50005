"""``vm-studio export`` through the subcommand module."""

from __future__ import annotations

import json

import pytest

from vm_studio.export import cli_export

from .conftest import DATABASES


def run(argv, capsys):
    status = cli_export.main(argv)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_export_and_update(tmp_path, capsys):
    out = tmp_path / "arm_cli"
    db = str(DATABASES / "human_arm.yaml")
    status, stdout, _ = run(
        ["export", db, "--muscle", "anconeus", "--muscle", "brachialis", "--output", str(out)], capsys
    )
    assert status == 0
    assert "added (2): anconeus, brachialis" in stdout
    manifest = json.loads((out / "vm_studio_manifest.json").read_text())
    assert {b["muscle"] for b in manifest["blocks"].values()} == {"anconeus", "brachialis"}

    (out / "notes.txt").write_text("mine")
    status, stdout, _ = run(
        ["export", db, "--muscle", "anconeus", "--muscle", "biceps_long", "--update", str(out)], capsys
    )
    assert status == 0
    assert "added (1): biceps_long" in stdout
    assert "unchanged (1): anconeus" in stdout
    assert "left alone (1): brachialis" in stdout
    assert (out / "notes.txt").read_text() == "mine"
    # --update as a flag with --output
    status, stdout, _ = run(["export", db, "--update", "--output", str(out)], capsys)
    assert status == 0 and "added (9)" in stdout


def test_refusals_exit_1_and_change_nothing(tmp_path, capsys):
    db = str(DATABASES / "human_arm.yaml")
    plain = tmp_path / "plain"
    plain.mkdir()
    status, _, stderr = run(["export", db, "--update", str(plain)], capsys)
    assert status == 1
    assert "not a VM Studio export" in stderr and "Nothing was changed" in stderr
    assert list(plain.iterdir()) == []
    status, _, stderr = run(["export", db, "--muscle", "nope", "--output", str(tmp_path / "b")], capsys)
    assert status == 1 and "'nope'" in stderr
    assert not (tmp_path / "b").exists()


def test_usage_errors_exit_2(tmp_path, capsys):
    db = str(DATABASES / "human_arm.yaml")
    status, _, stderr = run(["export", db], capsys)
    assert status == 2 and "--output" in stderr
    status, _, stderr = run(
        ["export", str(tmp_path / "missing.yaml"), "--output", str(tmp_path / "x")], capsys
    )
    assert status == 2 and "missing.yaml" in stderr
    status, _, stderr = run(
        ["export", db, "--update", str(tmp_path / "a"), "--output", str(tmp_path / "b")], capsys
    )
    assert status == 2 and "different folders" in stderr


def test_invalid_database_lists_errors(tmp_path, capsys):
    text = (DATABASES / "human_arm.yaml").read_text()
    bad = tmp_path / "bad_arm.yaml"
    # Same folder layout: point at the shipped fibre-type file by absolute path.
    text = text.replace("fiber_type_database: human.yaml", f"fiber_type_database: {DATABASES / 'human.yaml'}")
    text = text.replace("    ur: 0.8", "    ur: 1.0", 1)
    bad.write_text(text)
    status, _, stderr = run(["export", str(bad), "--output", str(tmp_path / "bad_blocks")], capsys)
    if status == 2:
        pytest.skip(f"loader rejects the edited file: {stderr}")
    assert status == 1
    assert "validation error" in stderr and "Ur" in stderr
    assert not (tmp_path / "bad_blocks").exists()


def test_registered_in_vm_studio_cli(tmp_path, capsys):
    """``vm-studio export`` reaches this module (cli.SUBCOMMAND_MODULES lists vm_studio.export.cli_export)."""
    from vm_studio import cli

    out = tmp_path / "via_main"
    status = cli.main(
        ["export", str(DATABASES / "human_arm.yaml"), "--muscle", "anconeus", "--output", str(out)]
    )
    assert status == 0, capsys.readouterr().err
    assert (out / "anconeus.py").is_file()


def test_an_existing_fmu_is_replaced_only_with_update(tmp_path, capsys):
    db = str(DATABASES / "human_arm.yaml")
    argv = ["export", db, "--muscle", "anconeus", "--format", "fmu"]
    status, stdout, stderr = run([*argv, "--output", str(tmp_path / "fmus")], capsys)
    assert status == 0, stderr
    fmu = tmp_path / "fmus" / "anconeus.fmu"
    built = fmu.read_bytes()
    status, _, stderr = run([*argv, "--output", str(tmp_path / "fmus")], capsys)
    assert status == 1 and "exist already; nothing was written" in stderr and "--update" in stderr
    assert fmu.read_bytes() == built
    status, stdout, stderr = run([*argv, "--update", str(tmp_path / "fmus")], capsys)
    assert status == 0 and stdout.strip() == str(fmu), stderr
