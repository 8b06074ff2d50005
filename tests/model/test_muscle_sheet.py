"""The Qt-free cells of the muscle sheet and the PCSA table (vm_studio.model.muscle_sheet), the muscles
using a fibre type (vm_studio.model.edits), the recruitment figures' data
(vm_studio.model.recruitment_figures) and the fibre-type editor's sampled curves
(vm_studio.model.fiber_samples)."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from vm_studio.model import derived, edits, fiber_samples, muscle_sheet, recruitment_figures
from vm_studio.model.muscles import TypeComposition
from vm_studio.model.validation import Issue


# ----------------------------------------------------------------------------------- cells
@pytest.mark.parametrize(
    ("value", "text"),
    [(1 / 3, "0.333333"), (float("nan"), "–"), (None, ""), (5, "5"), (True, "True"), ("m100", "m100")],
)
def test_numbers_are_shown_at_six_significant_digits(value, text):
    assert muscle_sheet.format_number(value) == text


def test_columns_and_headers():
    assert muscle_sheet.COMPOSITION_PREFIX == "composition:"
    assert muscle_sheet.composition_key("S") == "composition:S"
    assert muscle_sheet.header_text("composition:S") == "S: fraction/units"
    assert muscle_sheet.header_text("mass_g").endswith("(g)")
    assert muscle_sheet.DERIVED_KEYS.issubset(muscle_sheet.BASE_COLUMNS)


def test_composition_and_method_texts():
    assert muscle_sheet.composition_text(None) == "0/0"
    assert muscle_sheet.parse_composition("0.6/5") == (0.6, 5)
    assert muscle_sheet.method_text(TypeComposition(0.5, 0)) == ""
    assert muscle_sheet.method_text(TypeComposition(0.5, 3, [0.1, 0.15, 0.25], "equal")) == "equal"
    geometric = TypeComposition(0.5, 3, [0.1, 0.15, 0.25], "geometric", geometric_g=0.25)
    assert muscle_sheet.method_text(geometric) == "0.25-geometric"


def test_raw_values_are_the_domain_values(muscle_db):
    m100 = muscle_db.muscles[0]
    assert muscle_sheet.raw_value(muscle_db, 0, "pcsa_cm2") == derived.pcsa_cm2(m100)
    assert muscle_sheet.raw_value(muscle_db, 0, "f0_n") == derived.f0_n(m100, muscle_db.fiber_db)
    assert muscle_sheet.raw_value(muscle_db, 0, "mass_g") == 100.0
    assert muscle_sheet.raw_value(muscle_db, 0, "composition:S").n_units == 5
    assert muscle_sheet.raw_value(muscle_db, 0, "composition:SS") is None


def test_types_in_rank_order_skip_unnamed_types(human_db):
    names = muscle_sheet.types_in_rank_order(human_db)
    ranks = [human_db.type_by_name(n)["rank"] for n in names]
    assert ranks == sorted(ranks) and set(names) == {ft["name"] for ft in human_db.types}


# ----------------------------------------------------------------------------------- entries
def test_an_entry_becomes_one_unapplied_command(muscle_db):
    command = muscle_sheet.set_command(muscle_db, 0, "mass_g", "120")
    assert muscle_db.muscles[0].mass_g == 100.0
    command.apply()
    assert muscle_db.muscles[0].mass_g == 120.0
    muscle_sheet.set_command(muscle_db, 0, "composition:S", "0.5/3").apply()
    comp = muscle_db.muscles[0].composition["S"]
    assert (comp.fraction, comp.n_units) == (0.5, 3)


@pytest.mark.parametrize(
    ("key", "text", "message"),
    [
        ("pcsa_cm2", "3", "derived and read-only"),
        ("name", " m250 ", "a muscle named 'm250' exists already (row 2)"),
        ("composition:S", "half", "expected 'fraction/number of units' such as 0.6/5, got 'half'"),
        ("mass_g", "heavy", "must be a number, got 'heavy'"),
    ],
)
def test_a_bad_entry_is_refused_and_changes_nothing(muscle_db, key, text, message):
    before = muscle_db.muscles[0].copy()
    with pytest.raises(ValueError, match=re.escape(message)):
        muscle_sheet.set_command(muscle_db, 0, key, text)
    assert muscle_db.muscles[0] == before


def test_unit_pcsa_entries(muscle_db):
    muscle_sheet.unit_pcsa_command(muscle_db, 0, "S", 0, " 0.1 ").apply()
    assert muscle_db.muscles[0].composition["S"].unit_pcsa[0] == 0.1
    for text, message in (("abc", "must be a number"), ("-1", ">= 0"), ("nan", "finite"), ("inf", "finite")):
        with pytest.raises(ValueError, match=message):
            muscle_sheet.unit_pcsa_command(muscle_db, 0, "S", 0, text)


# ----------------------------------------------------------------------------------- issues
def test_issues_mark_their_cells(muscle_db):
    issues = [
        Issue("warning", {"row": 0, "field": "mass_g"}, "light"),
        Issue("error", {"muscle": "m100", "field": "mass_g"}, "negative"),
        Issue("warning", {"row": 1, "field": "composition"}, "fractions sum to 0.9"),
        Issue("error", {"row": 2, "type": "SS", "field": "composition"}, "too many units"),
        Issue("error", {"muscle": "absent", "field": "mass_g"}, "nowhere"),
        Issue("error", {"field": "mass_g"}, "no row"),
        Issue("warning", {"row": 2}, "unnamed"),
    ]
    cells = muscle_sheet.cell_issues(issues, muscle_db, ["S", "F"])
    assert cells[(0, "mass_g")] == muscle_sheet.CellIssue("error", "light\nnegative")
    assert {key for row, key in cells if row == 1} == {"composition:S", "composition:F"}
    assert cells[(2, "composition:SS")].severity == "error"
    assert cells[(2, "name")] == muscle_sheet.CellIssue("warning", "unnamed")
    assert len(cells) == 5


# ----------------------------------------------------------------------------------- users of a type
def test_muscles_using_a_type(muscle_db):
    assert edits.muscles_using_type(muscle_db, "S") == ["m100", "m250"]
    assert edits.muscles_using_type(muscle_db, "F") == ["m100", "m150"]
    assert edits.muscles_using_type(muscle_db, "SS") == ["m150"]
    assert edits.muscles_using_type(muscle_db, "absent") == []
    muscle_db.set_composition(1, "S", 0.0, 0)
    assert edits.muscles_using_type(muscle_db, "S") == ["m100"]


# ----------------------------------------------------------------------------------- recruitment
def test_unit_thresholds_rise_to_ur(muscle_db):
    thresholds = recruitment_figures.unit_thresholds(muscle_db, 0)
    assert len(thresholds) == 7 and {t for t, _ in thresholds} == {"S", "F"}
    assert max(thresholds.values()) == pytest.approx(0.8)  # Ur x the whole PCSA (spec 4.3)
    assert all(0 < t <= 0.8 + 1e-12 for t in thresholds.values())


def test_recruitment_figures_of_a_natural_muscle(muscle_db):
    data = recruitment_figures.recruitment_plot_data(muscle_db.muscles[0], muscle_db.fiber_db, "natural")
    u = data["u"]
    assert data["mode"] == "natural" and len(data["curves"]) == 7
    assert np.all(np.diff(u) > 0) and u[0] == 0.0 and u[-1] == 1.0
    assert data["recruited"][-1] == pytest.approx(1.0)  # every unit recruited at U = 1
    assert data["recruited"][0] == 0.0
    assert [first for _, first in data["curve_types"]].count(True) == 2  # one legend entry per type


def test_fes_figures_have_no_envelopes(muscle_db):
    data = recruitment_figures.recruitment_plot_data(muscle_db.muscles[0], muscle_db.fiber_db, "fes")
    assert data["mode"] == "fes" and data["curves"] == [] and data["recruited"][-1] == pytest.approx(1.0)


# ----------------------------------------------------------------------------------- sampled curves
def test_sampled_curves_are_the_core_equations(human_db):
    ft = human_db.types[0]
    L = np.array([0.8, 1.0, 1.2])
    fl = fiber_samples.fl_curve(L, ft)
    assert fl[1] == pytest.approx(1.0) and np.all(fl < 1.0 + 1e-12)  # FL(L0) = 1 (spec 1.1 item 4)
    assert fiber_samples.fv_curve(np.array([0.0]), 1.0, ft)[0] == pytest.approx(1.0)  # FV(0) = 1
    lt = np.linspace(*fiber_samples.FSE_LENGTHS_L0T)
    assert np.all(np.diff(fiber_samples.fse_curve(lt, human_db.globals)) >= 0)


def test_protocol_inputs(human_db):
    ft = human_db.types[0]
    fmin, fmax = float(ft["fmin_f05"]), float(ft["fmax_f05"])
    tetanus = fiber_samples.protocol_inputs("tetanus", ft)
    assert len(tetanus) == 4
    assert [max(f) for _, _, f in tetanus] == pytest.approx(list(np.linspace(fmin, fmax, 4)), abs=1e-6)
    label, t, f_env = fiber_samples.protocol_inputs("twitch", ft)[0]
    assert label == "pulse" and math.isclose(t[-1], 0.6)
    assert np.all(f_env[t < 0.025] == fmax) and np.all(f_env[t >= 0.025] == 0.0)
    with pytest.raises(ValueError, match="unknown protocol"):
        fiber_samples.protocol_inputs("yield", ft)


def test_force_of_a_simulation_result():
    assert fiber_samples.force_of({"force_F0": [0.0, 0.5]}).tolist() == [0.0, 0.5]
    with pytest.raises(KeyError, match="no force"):
        fiber_samples.force_of({"time_s": [0.0]})
