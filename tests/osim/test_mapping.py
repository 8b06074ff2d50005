"""The OpenSim -> VM mapping without OpenSim: tendon ratio from FSE (spec 1.1), PCSA/mass/F0 (spec 3.2),
pennation, default composition, option checks."""

from __future__ import annotations

import math

import pytest

from vm_studio.model import derived
from vm_studio.model.fibertypes import FiberTypeDatabase
from vm_studio.model.storage import load_fiber_db
from vm_studio.osim.mapping import (
    CompositionEntry,
    ImportOptions,
    OpenSimMuscle,
    default_composition,
    map_muscle,
    rounded,
    tendon_length_at_force_l0t,
    tendon_ratio,
)

from .conftest import DATABASES, HUMAN


def fse(lt, ct=27.8, kt=0.0047, lrt=0.964):
    """FSE of spec 1.1 item 1, written out independently."""
    return ct * kt * math.log(1.0 + math.exp((lt - lrt) / kt))


@pytest.fixture(scope="module")
def human():
    return load_fiber_db(HUMAN)


def trilong(**changes):
    values = dict(
        name="TRIlong",
        class_name="Thelen2003Muscle",
        max_isometric_force_n=798.52,
        optimal_fiber_length_m=0.134,
        tendon_slack_length_m=0.143,
        pennation_angle_at_optimal_rad=0.20943951,
        path_lmax_m=0.3848,
        path_lmax_text="(test)",
    )
    values.update(changes)
    return OpenSimMuscle(**values)


def test_tendon_length_at_one_percent_f0_inverts_fse():
    lt = tendon_length_at_force_l0t({"ct": 27.8, "kt": 0.0047, "lrt": 0.964}, 0.01)
    assert lt == pytest.approx(0.9521019400, abs=1e-10)
    assert fse(lt) == pytest.approx(0.01, rel=1e-12)
    # the paper: the slack length is about 5 % shorter than L0T
    assert 1.0 / lt - 1.0 == pytest.approx(0.0503, abs=1e-4)
    # and FSE(1.0) is about F0 (L0T is the tendon length at F0)
    assert tendon_length_at_force_l0t({"ct": 27.8, "kt": 0.0047, "lrt": 0.964}, fse(1.0)) == pytest.approx(
        1.0
    )


def test_tendon_ratio_option_overrides_the_fse_rule(human):
    assert tendon_ratio(human, ImportOptions()) == pytest.approx(0.9521019400, abs=1e-10)
    assert tendon_ratio(human, ImportOptions(tendon_ratio=1.0)) == 1.0
    assert tendon_ratio(human, ImportOptions(slack_force_f0=0.05)) == pytest.approx(
        0.964 + 0.0047 * math.log(math.expm1(0.05 / (27.8 * 0.0047))), abs=1e-12
    )


@pytest.mark.parametrize(
    ("kwargs", "needle"),
    [
        ({"pennation": "sine"}, "pennation must be one of ignore, cosine"),
        ({"tendon_ratio": 1.2}, "tendon ratio (slack length / L0T) must lie in [0.5, 1]"),
        ({"tendon_ratio": math.nan}, "tendon ratio"),
        ({"slack_force_f0": 0.0}, "slack force must lie in (0, 1) F0"),
        ({"ur": 1.0}, "Ur must lie in (0, 1)"),
    ],
)
def test_bad_options_are_refused(kwargs, needle):
    with pytest.raises(ValueError) as info:
        ImportOptions(**kwargs)
    assert needle in str(info.value)


def test_mapped_row_gives_back_force_and_lengths(human):
    mapped = map_muscle(trilong(), human, ImportOptions(), "arm26.osim").muscle
    assert mapped.name == "TRIlong"
    assert mapped.l0_cm == 13.4
    assert mapped.l0t_cm == pytest.approx(14.3 / 0.9521019400080287, rel=1e-11)
    assert mapped.path_lmax_cm == pytest.approx(38.48, rel=1e-11)
    assert mapped.ur == 0.8
    # spec 3.2: the editor's derived columns give back PCSA = F / 31.8 and F0 = max_isometric_force
    assert derived.pcsa_cm2(mapped) == pytest.approx(798.52 / 31.8, rel=1e-11)
    assert derived.f0_n(mapped, human) == pytest.approx(798.52, rel=1e-11)
    assert mapped.mass_g == pytest.approx(798.52 / 31.8 * 13.4 * 1.06, rel=1e-11)
    # default composition: 50/50 S and F, 5 units each, default apportioning (spec 4.1: x(RR+i)/sum)
    assert list(mapped.composition) == ["S", "F"]
    s = mapped.composition["S"]
    assert (s.fraction, s.n_units, s.method) == (0.5, 5, "default")
    assert s.unit_pcsa == pytest.approx([0.5 * (2 + i) / 25 for i in range(1, 6)])
    assert mapped.composition["F"].unit_pcsa == pytest.approx([0.5 * (3 + i) / 30 for i in range(1, 6)])


def test_comments_name_every_origin(human):
    text = map_muscle(trilong(), human, ImportOptions(), "arm26.osim").muscle.comments
    for needle in (
        "OpenSim muscle: TRIlong (Thelen2003Muscle) of arm26.osim",
        "L0 = optimal_fiber_length 0.134 m = 13.4 cm",
        "pennation_angle_at_optimal 0.20944 rad = 12 deg not applied",
        "--pennation cosine would give 13.1072 cm",
        "L0T = tendon_slack_length 0.143 m / 0.952102 = 15.0194 cm",
        "FSE carries 0.01 F0 with cT 27.8, kT 0.0047, LrT 0.964",
        "F0 = max_isometric_force 798.52 N",
        "PCSA = F0 / specific tension 31.8 N/cm^2 = 25.1107 cm^2",
        "mass = PCSA x L0 x 1.06 g/cm^3 = 356.672 g",
        "path_lmax = maximal musculotendon length 38.48 cm (test)",
        "composition S 0.5 (5 units), F 0.5 (5 units)",
        "Ur 0.8 (VM default)",
    ):
        assert needle in text, needle


def test_cosine_pennation_projects_the_fibre_length(human):
    mapped = map_muscle(trilong(), human, ImportOptions(pennation="cosine"), "arm26.osim").muscle
    assert mapped.l0_cm == pytest.approx(13.4 * math.cos(0.20943951), rel=1e-11)
    assert mapped.l0_cm == pytest.approx(13.1072, abs=1e-4)
    # the force is kept: PCSA = F/31.8 whatever L0
    assert derived.f0_n(mapped, human) == pytest.approx(798.52, rel=1e-11)
    assert "x cos(pennation_angle_at_optimal 0.20944 rad = 12 deg) = 13.1072 cm" in mapped.comments


def test_given_composition_and_ratio(human):
    entries = [CompositionEntry("S", 0.35, 3), CompositionEntry("F", 0.65, 2)]
    mapped = map_muscle(
        trilong(), human, ImportOptions(tendon_ratio=1.0), "arm26.osim", entries, "from comp.csv lines 2, 3"
    ).muscle
    assert mapped.l0t_cm == 14.3
    assert {k: (c.fraction, c.n_units) for k, c in mapped.composition.items()} == {
        "S": (0.35, 3),
        "F": (0.65, 2),
    }
    assert sum(mapped.composition["S"].unit_pcsa) == pytest.approx(0.35)
    assert "from comp.csv lines 2, 3" in mapped.comments
    assert "given with --tendon-ratio" in mapped.comments


@pytest.mark.parametrize(
    ("change", "needle"),
    [
        ({"max_isometric_force_n": 0.0}, "max_isometric_force must be > 0"),
        ({"optimal_fiber_length_m": -0.1}, "optimal_fiber_length must be > 0"),
        ({"tendon_slack_length_m": math.nan}, "tendon_slack_length must be > 0"),
        ({"pennation_angle_at_optimal_rad": math.pi / 2}, "pennation_angle_at_optimal must lie in [0, pi/2)"),
    ],
)
def test_unmappable_properties_name_muscle_and_property(human, change, needle):
    with pytest.raises(ValueError) as info:
        map_muscle(trilong(**change), human, ImportOptions(), "arm26.osim")
    assert "muscle 'TRIlong' of arm26.osim" in str(info.value)
    assert needle in str(info.value)


def test_default_composition_takes_the_two_highest_ranks(human):
    assert default_composition(human) == [CompositionEntry("S", 0.5, 5), CompositionEntry("F", 0.5, 5)]
    feline = load_fiber_db(DATABASES / "feline.yaml")
    assert [e.type_name for e in default_composition(feline, 3)] == ["S", "F"]
    single = FiberTypeDatabase(human.globals, [human.types[1].copy()], human.path)
    assert default_composition(single) == [CompositionEntry("S", 1.0, 5)]


def test_rounding_keeps_twelve_digits():
    assert rounded(0.134 * 100.0) == 13.4
    assert rounded(1.0 / 3.0) == 0.333333333333
    assert rounded(0.0) == 0.0
