"""Auto-scaling (spec 2.1-2.4) against spec 8.5: the shipped feline database scaled to the human one.

Mapping feline -> human used below (spec 1.3, 1.4, 1.5, 7.1):

- human S  <- feline SS (soleus): SL 2.4 -> 2.7 (ω 1.26 -> 1.124355), then V0.5 -> -1 with
  "FV & energy rates only" (Vmax, bV), then f0.5 8.5 -> 12 with "time constants only"
  (Tf 48.4/32/66.4/35.6 -> 34.2833/22.6667/47.0333/25.2167, the erratum values).
- human F  <- feline F (caudofemoralis): SL (ω 0.81 -> 0.746328), V0.5 -> -1.67 FV only
  (Vmax -14, bV 1.05), f0.5 34 -> 20 time constants only (12.1/8/16.6/8.9 -> 20.57/13.6/28.22/15.13).
- human SS <- feline SS with f0.5 8.5 -> 6 and V0.5 -> -0.5 (the derived set of spec 1.4).
- feline S is SS scaled f0.5 8.5 -> 20 "time constants and V0.5" (decisions 3), which is how the
  shipped file was generated; its Tf equal human F's, and scaling it to 12 pps gives human S again.

Spec erratum found here: spec 8.5 gives Vmax -7.879976 / bV 0.349359 (SS -> S) and -9.151760 / 0.686382
(F -> F) with r = 1/0.51523 and 1.67/2.5547, i.e. computed from the *printed* Fig. 3A V0.5. Virtual
Muscle recomputes V0.5 = Vmax/(cV0+cV1+2) on load (spec 2.5), so the shipped database has
V0.5 = -0.5152284 and -2.5547445, giving -7.88 / 0.349360 and -9.151606 / 0.686370; these are the values
of the unrounded MSMS human database (spec 1.3: -7.88, 0.34936, -9.1516, 0.68637), which the 8.5
figures miss in their 5th digit. Both are tested: the spec's figures with the printed V0.5 set by hand,
the MSMS figures from the shipped file.
"""

import pytest

from vm_studio.model import scaling
from vm_studio.model.scaling import Change, apply_changes

SIX = 1e-6  # "to at least 6 significant digits" (relative)


def sig(x, digits=6):
    """``x`` rounded to ``digits`` significant digits, to compare with a figure printed in the spec."""
    return float(f"{x:.{digits}g}")


def _apply(db, changes):
    apply_changes(db, changes)
    return {(c.type_index, c.key): c.new for c in changes}


def test_sarcomere_length_intermediates_spec_8_5():
    slow = scaling.fl_scaling_terms(1.26, 2.3, 1.62, 2.4, 2.7)
    fast = scaling.fl_scaling_terms(0.81, 1.55, 2.12, 2.4, 2.7)
    assert sig(slow["q"]) == 0.249296
    assert sig(fast["q"]) == 0.345939
    assert (sig(slow["l_a"], 5), sig(slow["l_d"])) == (0.84880, 1.12611)
    assert (sig(fast["l_a"], 5), sig(fast["l_d"])) == (0.80886, 1.17277)
    assert (sig(slow["s_a"]), sig(slow["s_d"], 5)) == (-10.7663, 7.4552)
    assert (sig(fast["s_a"], 5), sig(fast["s_d"], 5)) == (-4.8910, 3.9872)
    assert sig(slow["dl_a"], 5) == 0.020470 and fast["dl_a"] == slow["dl_a"]
    assert sig(slow["dl_d"], 4) == -0.006829 and fast["dl_d"] == slow["dl_d"]
    assert sig(slow["d_omega"]) == -0.135645
    assert sig(fast["d_omega"], 5) == -0.063672
    # Closed forms: A(SL)/SL = 1 - 0.442142857/SL, D(SL)/SL = 1 + 0.1475/SL (spec 2.1 steps 4-6).
    assert slow["dl_a"] == pytest.approx((0.185 - 0.1 + 0.1 / 0.28) * (1 / 2.4 - 1 / 2.7), rel=1e-14)
    assert slow["dl_d"] == pytest.approx(0.1475 * (1 / 2.7 - 1 / 2.4), rel=1e-12)


def test_corrected_derivative_gives_the_other_omega():
    swapped = scaling.fl_scaling_terms(1.26, 2.3, 1.62, 2.4, 2.7)["omega_new"]
    correct = scaling.fl_scaling_terms(1.26, 2.3, 1.62, 2.4, 2.7, corrected_derivative=True)["omega_new"]
    assert round(swapped, 2) == 1.12 and round(correct, 2) == 1.15  # spec 7.4


def test_scale_sarcomere_length_feline_to_human(feline_db):
    changes = scaling.scale_sarcomere_length(feline_db, 2.7)
    assert changes[0] == Change(None, "sarcomere_length_um", 2.4, 2.7)
    new = _apply(feline_db, changes)
    assert sig(new[(None, "lr2")]) == 0.702222
    assert new[(None, "lr2")] == pytest.approx(0.79 * 2.4 / 2.7, rel=1e-15)
    assert new[(None, "k2")] == pytest.approx(-21.0375, rel=1e-12)
    assert sig(new[(0, "omega")], 7) == 1.124355  # SS
    assert sig(new[(1, "omega")], 7) == 1.124355  # S (same FL as SS)
    assert sig(new[(2, "omega")]) == 0.746328  # F
    assert feline_db.globals["sarcomere_length_um"] == 2.7
    assert {c.key for c in changes} == {"sarcomere_length_um", "lr2", "k2", "omega"}  # β, ρ, FPE1 kept


def test_full_feline_to_human_pipeline(feline_db):
    db = feline_db
    _apply(db, scaling.scale_sarcomere_length(db, 2.7))
    ss, f = db.type_index("SS"), db.type_index("F")
    # SS -> human S
    v = _apply(db, scaling.scale_v_half(db, ss, -1.0, False))
    assert set(k for _, k in v) == {"v_half_l0_per_s", "vmax_l0_per_s", "bv_l0_per_s", "ch0", "ch3"}
    assert v[(ss, "vmax_l0_per_s")] == pytest.approx(-7.88, rel=1e-14)  # MSMS DB value
    assert sig(v[(ss, "bv_l0_per_s")]) == 0.349360  # MSMS 0.34936
    assert v[(ss, "vmax_l0_per_s")] == pytest.approx(-7.879976, rel=5e-6)  # spec 8.5 (printed V0.5)
    t = _apply(db, scaling.scale_f_half(db, ss, 12.0, False))
    assert [sig(t[(ss, k)]) for k in scaling.TIME_CONSTANT_KEYS] == [34.2833, 22.6667, 47.0333, 25.2167]
    assert t[(ss, "tf1_ms")] == pytest.approx(48.4 * 8.5 / 12, rel=1e-14)
    assert db.types[ss]["v_half_l0_per_s"] == -1.0 and db.types[ss]["f_half_pps"] == 12.0
    # F -> human F
    v = _apply(db, scaling.scale_v_half(db, f, -1.67, False))
    assert v[(f, "vmax_l0_per_s")] == pytest.approx(-9.1516, rel=1e-5)  # MSMS DB value
    assert v[(f, "vmax_l0_per_s")] == pytest.approx(-14 * 1.67 * 5.48 / 14, rel=1e-14)
    assert v[(f, "bv_l0_per_s")] == pytest.approx(0.68637, rel=1e-5)  # MSMS DB value
    assert v[(f, "ch0")] == pytest.approx(1.6866, rel=1e-4)  # MSMS DB energy constant
    t = _apply(db, scaling.scale_f_half(db, f, 20.0, False))
    assert [t[(f, k)] for k in scaling.TIME_CONSTANT_KEYS] == pytest.approx(
        [20.57, 13.6, 28.22, 15.13], rel=1e-13
    )
    # Unscaled: TL, TS, TY, VY, af, nf, sag, yield, cV0, cV1, aV.
    assert db.types[f]["ts_ms"] == 43.0 and db.types[f]["nf1"] == 3.31 and db.types[f]["cv1"] == 9.18


def test_v_half_scaling_with_printed_fig3a_values_spec_8_5(feline_db):
    """With V0.5 as printed in Fig. 3A the spec's 8.5 figures come out to every digit."""
    db = feline_db
    db.set_type_value(0, "v_half_l0_per_s", -0.51523)
    db.set_type_value(2, "v_half_l0_per_s", -2.5547)
    ss = _apply(db, scaling.scale_v_half(db, 0, -1.0))
    assert sig(ss[(0, "vmax_l0_per_s")], 7) == -7.879976
    assert sig(ss[(0, "bv_l0_per_s")]) == 0.349359
    fast = _apply(db, scaling.scale_v_half(db, 2, -1.67))
    assert sig(fast[(2, "vmax_l0_per_s")], 7) == -9.151760
    assert sig(fast[(2, "bv_l0_per_s")]) == 0.686382
    assert sig(1.67 / 2.5547) == 0.653697 and sig(1 / 0.51523, 7) == 1.940881


def test_feline_s_is_ss_scaled_to_20_pps(feline_db):
    db = feline_db
    s = db.types[1]
    changes = scaling.scale_f_half(db, 0, 20.0, True)
    new = {c.key: c.new for c in changes}
    for key in ("f_half_pps", "v_half_l0_per_s", "vmax_l0_per_s", "bv_l0_per_s", *scaling.TIME_CONSTANT_KEYS):
        assert new[key] == s[key], key  # bit-identical: the shipped S was produced this way
    assert s["v_half_l0_per_s"] == pytest.approx(-1.2123, rel=3e-5)  # spec 7.1
    assert s["vmax_l0_per_s"] == pytest.approx(-9.553, rel=1e-4) and s["bv_l0_per_s"] == pytest.approx(
        0.4235, rel=1e-4
    )
    # ... and scaled to V0.5 -1 (FV only) and 12 pps (time constants only) it is human S.
    _apply(db, scaling.scale_v_half(db, 1, -1.0, False))
    _apply(db, scaling.scale_f_half(db, 1, 12.0, False))
    assert [sig(db.types[1][k]) for k in scaling.TIME_CONSTANT_KEYS] == [34.2833, 22.6667, 47.0333, 25.2167]
    assert db.types[1]["vmax_l0_per_s"] == pytest.approx(-7.88, rel=1e-13)
    assert db.types[1]["v_half_l0_per_s"] == pytest.approx(-1.0, rel=1e-13)


def test_human_ss_derivation_and_historical_values(feline_db):
    db = feline_db
    _apply(db, scaling.scale_f_half(db, 0, 6.0, False))
    assert [round(db.types[0][k], 1) for k in scaling.TIME_CONSTANT_KEYS] == [68.6, 45.3, 94.1, 50.4]
    _apply(db, scaling.scale_v_half(db, 0, -0.5, False))
    assert db.types[0]["vmax_l0_per_s"] == pytest.approx(-3.94, rel=1e-14)
    # 0.18·0.5/0.5152284 = 0.174680; spec 1.4 prints (and human.yaml ships) it rounded, 0.175.
    assert sig(db.types[0]["bv_l0_per_s"]) == 0.174680 and sig(db.types[0]["bv_l0_per_s"], 3) == 0.175
    # The uncorrected paper: SS at 6 pps scaled to 12 halves the time constants (spec 8.5).
    db.set_type_value(0, "f_half_pps", 6.0)
    for k, v in zip(scaling.TIME_CONSTANT_KEYS, (48.4, 32.0, 66.4, 35.6), strict=True):
        db.set_type_value(0, k, v)
    new = {c.key: c.new for c in scaling.scale_f_half(db, 0, 12.0)}
    assert [new[k] for k in scaling.TIME_CONSTANT_KEYS] == pytest.approx([24.2, 16.0, 33.2, 17.8], rel=1e-14)


def test_coupled_scaling_keeps_ratio_and_sign_rules(human_db):
    db = human_db
    f = db.type_index("F")
    changes = scaling.scale_v_half(db, f, 2.0, True)  # positive input is forced negative
    new = {c.key: c.new for c in changes}
    r = 2.0 / 1.6697080291970805
    assert new["v_half_l0_per_s"] == -2.0
    assert new["f_half_pps"] == pytest.approx(20 * r, rel=1e-14)
    assert new["tf1_ms"] == pytest.approx(20.6 / r, rel=1e-14)
    assert new["f_half_pps"] / -new["v_half_l0_per_s"] == pytest.approx(20 / 1.6697080291970805, rel=1e-14)
    assert "tl_ms" not in new and "ts_ms" not in new and "ch1" not in new
    assert scaling.scale_f_half(db, f, -10.0)[0].new == 10.0
    explicit = {c.key: c.new for c in scaling.set_v_half_from_f_half(db, f)}
    assert explicit["v_half_l0_per_s"] == pytest.approx(-20 / 12, rel=1e-15)


def test_fresh_column_scales_nothing(human_db):
    from vm_studio.model.fibertypes import FiberType

    human_db.insert_type(3, FiberType.blank())
    assert scaling.scale_v_half(human_db, 3, -1.0) == [Change(3, "v_half_l0_per_s", 0.0, -1.0)]
    assert scaling.scale_f_half(human_db, 3, 10.0, True) == [Change(3, "f_half_pps", 0.0, 10.0)]
    changes = scaling.scale_sarcomere_length(human_db, 2.4)
    assert all(c.type_index != 3 for c in changes)  # ω = 0 stays 0
    with pytest.raises(ValueError):
        scaling.scale_sarcomere_length(human_db, 0.0)


def test_import_rescale_is_fl_only(feline_db, human_db):
    ft = feline_db.type_by_name("F")
    [(key, old, new)] = scaling.scale_fl_for_import(ft, 2.4, 2.7)
    assert (key, old) == ("omega", 0.81) and sig(new) == 0.746328
    feline_db.types[2].values["name"] = "Ffel"
    [copy] = scaling.import_types(human_db, feline_db, ["Ffel"], rescale_fl=True)
    assert sig(copy["omega"]) == 0.746328
    assert human_db.globals["k2"] == -21.0  # PE2 untouched on import
