"""Shared data of the OpenSim tests: the two models of tests/data/opensim and one import of arm26."""

from __future__ import annotations

from pathlib import Path

import opensim
import pytest

# OpenSim logs at Info to the console and to ./opensim.log; the tests need neither.
opensim.Logger.setLevelString("error")

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data" / "opensim"
ARM26 = DATA / "arm26.osim"
TUG_OF_WAR = DATA / "Tug_of_War_Millard.osim"
DATABASES = REPO / "databases"
HUMAN = DATABASES / "human.yaml"
HUMAN_ARM = DATABASES / "human_arm.yaml"
ARM26_MUSCLES = ("TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA")


@pytest.fixture(scope="session")
def arm26_import():
    """``import_muscle_db`` of every arm26 muscle with databases/human.yaml and default options."""
    from vm_studio.osim import import_muscle_db

    return import_muscle_db(ARM26, HUMAN)


@pytest.fixture(scope="session")
def arm26_opensim():
    """An independent OpenSim session on arm26: (model, default state)."""
    model = opensim.Model(str(ARM26))
    state = model.initSystem()
    return model, state


@pytest.fixture
def osim_cli(monkeypatch):
    """``vm_studio.cli.main`` with ``vm_studio.osim.cli_osim`` among its subcommand modules."""
    from vm_studio import cli

    if "vm_studio.osim.cli_osim" not in cli.SUBCOMMAND_MODULES:
        monkeypatch.setattr(cli, "SUBCOMMAND_MODULES", (*cli.SUBCOMMAND_MODULES, "vm_studio.osim.cli_osim"))
    return cli.main
