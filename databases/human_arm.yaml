format: vm-studio-muscles
version: 1
fiber_type_database: human.yaml
recruitment_mode: natural
default_apportion: default
comments: |
  Example human arm muscle database for VM Studio (elbow flexors/extensors and shoulder muscles of an
  adult male-sized arm). Types: S and F of human.yaml only; the super-slow SS type is meant for
  triceps-surae-like muscles (paper Appendix B, spec 1.4) and is not used here.

  Where the numbers come from
  - l0_cm (optimal fascicle length) and the tendon slack lengths are those of the upper-extremity model
    of Holzbaur, Murray & Delp 2005 (Ann Biomed Eng 33:829-840), as distributed in the OpenSim arm models;
    brachioradialis as well. Holzbaur took the elbow values from Murray et al. 1995/2000 and the shoulder
    values from Langenderfer et al. 2004 and others. Elbow muscles (biceps heads, brachialis,
    brachioradialis, triceps heads, anconeus): l0t_cm = slack / 0.952102, the slack length being the
    tendon length at which human.yaml's FSE carries 1 % F0 (the paper: the slack length is about 5 %
    shorter than L0T; vm-studio import-osim, docs/opensim.md). Shoulder muscles (deltoid heads,
    pectoralis major): l0t_cm = the slack length itself.
  - mass_g is DERIVED, not measured: mass = PCSA x L0 x 1.06 g/cm^3 (the same density VM uses, so the
    editor's PCSA column gives the PCSA back). PCSA = Holzbaur peak force / 137.4 N/cm^2, where 137.4 is
    the ratio that makes the three triceps heads (798.5 + 624.3 + 624.3 = 2047.1 N) add up to the
    combined triceps PCSA of 14.9 cm^2 measured by Murray, Buchanan & Delp 2000 (J Biomech 33:943-952).
    This keeps the relative sizes of Holzbaur's model and an absolute scale from a cadaver study.
    Brachioradialis uses Murray 2000's measured PCSA 1.2 cm^2 directly (Holzbaur's force implies 1.9).
    The resulting anconeus PCSA (2.55 cm^2) agrees with An et al. 1981 (2.5 cm^2), a useful check.
    F0 in VM Studio = PCSA x 31.8 N/cm^2 (human.yaml), lower than the model forces of Holzbaur, who
    used a much higher effective stress; VM's 31.8 is the paper's value and is kept.
  - path_lmax_cm of the six muscles of OpenSim's arm26 model (TRIlong, TRIlat, TRImed, BIClong, BICshort,
    BRA: triceps heads, biceps heads, brachialis) is their maximal musculotendon length over arm26's
    coordinate ranges (shoulder elevation -90 to 180 deg, elbow flexion 0 to 130 deg), computed with
    OpenSim by vm-studio import-osim (each muscle's comment gives the pose). The wide shoulder range
    stretches the two-joint triceps long head and biceps short head to fascicle Lmax 1.80 and 1.63 L0, and
    Holzbaur's triceps medial head is at 0.98 L0 at full flexion; vm-studio check warns about these
    three (outside 1.0-1.6 L0). For the other muscles path_lmax_cm is an ESTIMATE: it is chosen so
    that the fascicle Lmax of spec 3.2, Lmax = (Lpath - 0.956877*L0T)/L0, equals a target value between
    1.25 and 1.40 L0, i.e. Lpath = 0.956877*L0T + Lmax*L0. Targets: 1.35 for muscles with a large
    excursion relative to their fascicles (biceps long head - two joints, 56 % of L0 at the elbow alone
    per Murray 2000 - brachialis, brachioradialis), 1.40 for the very short-fibred anconeus, 1.30 for
    the two-joint triceps long head, the biceps short head and the shoulder muscles, 1.25 for the
    one-joint triceps heads (Murray 2000: 28 % of L0 excursion for the triceps long head at the elbow).
    (The targets of the arm26 muscles are no longer used.) If you use these muscles with a skeletal model,
    replace path_lmax_cm by the model's maximal musculotendon length over the joint range.
  - composition: fraction of whole-muscle PCSA per fibre type. S = percentage of type I fibres
    (myofibrillar ATPase) from the autopsy study of Johnson, Polgar, Weightman & Appleton 1973
    (J Neurol Sci 18:111-129), mean of surface and deep samples; F = 1 - S. Fibre-number percentages
    are used as a proxy for PCSA fractions; because type II fibres are usually larger, this somewhat
    overstates the slow PCSA. Heads of one muscle share the muscle's value. Values marked ASSUMED in a
    muscle's comment are not from Johnson et al.
  - ur = 0.8 (VM default) for all: these are large proximal muscles, which keep recruiting new motor
    units up to high forces (e.g. ~80-90 % of maximum in biceps and deltoid, Kukulka & Clamann 1981);
    lower values (0.5-0.7) suit small distal hand muscles, none of which is included.
  - n_units: 5 per type, default apportioning (spec 4.1).
  Conventions: lengths in cm, mass in g; l0t_cm is the tendon + aponeurosis length at F0 (VM's L0T);
  no pennation (VM has none). Numbers are for teaching and examples, not patient-specific modelling.
muscles:
  - name: biceps_long
    mass_g: 55.7
    l0_cm: 11.57
    l0t_cm: 28.6
    path_lmax_cm: 45.36
    ur: 0.8
    comments: "BIClong of Holzbaur, Murray & Delp 2005 (OpenSim muscle: BIClong of arm26.osim): L0 11.57 cm, tendon slack 27.23 cm; l0t_cm = slack / 0.952102 = 28.6 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 624.3 N / 137.4 N/cm^2 = 4.544 cm^2; x L0 11.57 cm x 1.06 g/cm^3 = 55.7 g. path_lmax = 45.36 cm: maximal musculotendon length of BIClong in arm26.osim over r_shoulder_elev [-90, 180] deg, r_elbow_flex [0, 130] deg (maximum at r_shoulder_elev = -78.41 deg, r_elbow_flex = 0 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 1.555 L0). Fibre types: S 0.46 = mean of Johnson et al. 1973 biceps brachii type I percentages (surface ~42 %, deep ~50 %)."
    composition:
      S: {fraction: 0.46, n_units: 5, method: default}
      F: {fraction: 0.54, n_units: 5, method: default}
  - name: biceps_short
    mass_g: 44.4
    l0_cm: 13.21
    l0t_cm: 20.2
    path_lmax_cm: 40.81
    ur: 0.8
    comments: "BICshort of Holzbaur, Murray & Delp 2005 (OpenSim muscle: BICshort of arm26.osim): L0 13.21 cm, tendon slack 19.23 cm; l0t_cm = slack / 0.952102 = 20.2 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 435.6 N / 137.4 N/cm^2 = 3.170 cm^2; x L0 13.21 cm x 1.06 g/cm^3 = 44.4 g. path_lmax = 40.81 cm: maximal musculotendon length of BICshort in arm26.osim over r_shoulder_elev [-90, 180] deg, r_elbow_flex [0, 130] deg (maximum at r_shoulder_elev = 180 deg, r_elbow_flex = 0 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 1.626 L0). Fibre types: S 0.46 = same biceps brachii value as the long head (Johnson et al. 1973 did not separate heads)."
    composition:
      S: {fraction: 0.46, n_units: 5, method: default}
      F: {fraction: 0.54, n_units: 5, method: default}
  - name: brachialis
    mass_g: 65.4
    l0_cm: 8.58
    l0t_cm: 5.62
    path_lmax_cm: 14.74
    ur: 0.8
    comments: "BRA of Holzbaur, Murray & Delp 2005 (OpenSim muscle: BRA of arm26.osim): L0 8.58 cm, tendon slack 5.35 cm; l0t_cm = slack / 0.952102 = 5.62 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 987.3 N / 137.4 N/cm^2 = 7.186 cm^2; x L0 8.58 cm x 1.06 g/cm^3 = 65.4 g. path_lmax = 14.74 cm: maximal musculotendon length of BRA in arm26.osim over r_elbow_flex [0, 130] deg (maximum at r_elbow_flex = 0 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 1.091 L0). Fibre types: S 0.46 ASSUMED equal to biceps (no brachialis value taken from Johnson et al. 1973; check before relying on it)."
    composition:
      S: {fraction: 0.46, n_units: 5, method: default}
      F: {fraction: 0.54, n_units: 5, method: default}
  - name: brachioradialis
    mass_g: 22.0
    l0_cm: 17.26
    l0t_cm: 13.97
    path_lmax_cm: 36.67
    ur: 0.8
    comments: "BRD of Holzbaur, Murray & Delp 2005: L0 17.26 cm, tendon slack 13.3 cm; l0t_cm = slack / 0.952102 = 13.97 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 1.2 cm^2 (Murray et al. 2000) x L0 17.26 cm x 1.06 g/cm^3 = 22.0 g (Lieber et al. 1992 weighed 16.6 g). path_lmax estimated (not in arm26): 0.956877 x 13.97 + 1.35 x 17.26 = 36.67 cm (fascicle Lmax 1.350 L0). Fibre types: S 0.40 from Johnson et al. 1973 brachioradialis (~40 % type I; value recalled, verify)."
    composition:
      S: {fraction: 0.4, n_units: 5, method: default}
      F: {fraction: 0.6, n_units: 5, method: default}
  - name: triceps_long
    mass_g: 82.5
    l0_cm: 13.4
    l0t_cm: 15.02
    path_lmax_cm: 38.48
    ur: 0.8
    comments: "TRIlong of Holzbaur, Murray & Delp 2005 (OpenSim muscle: TRIlong of arm26.osim): L0 13.4 cm, tendon slack 14.3 cm; l0t_cm = slack / 0.952102 = 15.02 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 798.5 N / 137.4 N/cm^2 = 5.811 cm^2; x L0 13.4 cm x 1.06 g/cm^3 = 82.5 g. path_lmax = 38.48 cm: maximal musculotendon length of TRIlong in arm26.osim over r_shoulder_elev [-90, 180] deg, r_elbow_flex [0, 130] deg (maximum at r_shoulder_elev = 111.1 deg, r_elbow_flex = 130 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 1.799 L0). Fibre types: S 0.35 = Johnson et al. 1973 triceps brachii (surface ~33 %, deep ~40 % type I)."
    composition:
      S: {fraction: 0.35, n_units: 5, method: default}
      F: {fraction: 0.65, n_units: 5, method: default}
  - name: triceps_lateral
    mass_g: 54.8
    l0_cm: 11.38
    l0t_cm: 10.29
    path_lmax_cm: 21.51
    ur: 0.8
    comments: "TRIlat of Holzbaur, Murray & Delp 2005 (OpenSim muscle: TRIlat of arm26.osim): L0 11.38 cm, tendon slack 9.8 cm; l0t_cm = slack / 0.952102 = 10.29 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 624.3 N / 137.4 N/cm^2 = 4.544 cm^2; x L0 11.38 cm x 1.06 g/cm^3 = 54.8 g. path_lmax = 21.51 cm: maximal musculotendon length of TRIlat in arm26.osim over r_elbow_flex [0, 130] deg (maximum at r_elbow_flex = 130 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 1.025 L0). Fibre types: S 0.35 = Johnson et al. 1973 triceps brachii (surface ~33 %, deep ~40 % type I)."
    composition:
      S: {fraction: 0.35, n_units: 5, method: default}
      F: {fraction: 0.65, n_units: 5, method: default}
  - name: triceps_medial
    mass_g: 54.8
    l0_cm: 11.38
    l0t_cm: 9.54
    path_lmax_cm: 20.27
    ur: 0.8
    comments: "TRImed of Holzbaur, Murray & Delp 2005 (OpenSim muscle: TRImed of arm26.osim): L0 11.38 cm, tendon slack 9.08 cm; l0t_cm = slack / 0.952102 = 9.54 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 624.3 N / 137.4 N/cm^2 = 4.544 cm^2; x L0 11.38 cm x 1.06 g/cm^3 = 54.8 g. path_lmax = 20.27 cm: maximal musculotendon length of TRImed in arm26.osim over r_elbow_flex [0, 130] deg (maximum at r_elbow_flex = 130 deg), computed with OpenSim by vm-studio import-osim (fascicle Lmax 0.979 L0). Fibre types: S 0.50 ASSUMED: no head-specific Johnson value; the medial head is described as richer in type I fibres than the lateral head, so 0.50 rather than 0.35."
    composition:
      S: {fraction: 0.5, n_units: 5, method: default}
      F: {fraction: 0.5, n_units: 5, method: default}
  - name: anconeus
    mass_g: 7.3
    l0_cm: 2.7
    l0t_cm: 1.89
    path_lmax_cm: 5.59
    ur: 0.8
    comments: "ANC of Holzbaur, Murray & Delp 2005: L0 2.7 cm, tendon slack 1.8 cm; l0t_cm = slack / 0.952102 = 1.89 cm (the tendon length at which human.yaml's FSE carries 1 % F0; vm-studio import-osim, docs/opensim.md). mass derived: PCSA 350.0 N / 137.4 N/cm^2 = 2.547 cm^2; x L0 2.7 cm x 1.06 g/cm^3 = 7.3 g. path_lmax estimated (not in arm26): 0.956877 x 1.89 + 1.4 x 2.7 = 5.59 cm (fascicle Lmax 1.401 L0). Fibre types: S 0.50 ASSUMED (not in Johnson et al. 1973; a postural, slow-rich muscle in most reports)."
    composition:
      S: {fraction: 0.5, n_units: 5, method: default}
      F: {fraction: 0.5, n_units: 5, method: default}
  - name: deltoid_anterior
    mass_g: 86.0
    l0_cm: 9.76
    l0t_cm: 9.3
    path_lmax_cm: 21.59
    ur: 0.8
    comments: "DELT1 of Holzbaur, Murray & Delp 2005: L0 9.76 cm, tendon slack 9.3 cm. mass derived: PCSA 1142.6 N / 137.4 N/cm^2 = 8.316 cm^2; x L0 9.76 cm x 1.06 g/cm^3 = 86.0 g. path_lmax estimated: 0.956877 x 9.3 + 1.3 x 9.76 = 21.59 cm (fascicle Lmax 1.300 L0). Fibre types: S 0.57 = mean of Johnson et al. 1973 deltoid type I percentages (surface ~53 %, deep ~61 %); heads not separated."
    composition:
      S: {fraction: 0.57, n_units: 5, method: default}
      F: {fraction: 0.43, n_units: 5, method: default}
  - name: deltoid_middle
    mass_g: 95.0
    l0_cm: 10.78
    l0t_cm: 11.0
    path_lmax_cm: 24.54
    ur: 0.8
    comments: "DELT2 of Holzbaur, Murray & Delp 2005: L0 10.78 cm, tendon slack 11.0 cm. mass derived: PCSA 1142.6 N / 137.4 N/cm^2 = 8.316 cm^2; x L0 10.78 cm x 1.06 g/cm^3 = 95.0 g. path_lmax estimated: 0.956877 x 11.0 + 1.3 x 10.78 = 24.54 cm (fascicle Lmax 1.300 L0). Fibre types: S 0.57 = Johnson et al. 1973 deltoid (surface ~53 %, deep ~61 %); heads not separated."
    composition:
      S: {fraction: 0.57, n_units: 5, method: default}
      F: {fraction: 0.43, n_units: 5, method: default}
  - name: deltoid_posterior
    mass_g: 27.4
    l0_cm: 13.67
    l0t_cm: 3.8
    path_lmax_cm: 21.41
    ur: 0.8
    comments: "DELT3 of Holzbaur, Murray & Delp 2005: L0 13.67 cm, tendon slack 3.8 cm. mass derived: PCSA 259.9 N / 137.4 N/cm^2 = 1.892 cm^2; x L0 13.67 cm x 1.06 g/cm^3 = 27.4 g. path_lmax estimated: 0.956877 x 3.8 + 1.3 x 13.67 = 21.41 cm (fascicle Lmax 1.300 L0). Fibre types: S 0.57 = Johnson et al. 1973 deltoid (surface ~53 %, deep ~61 %); heads not separated."
    composition:
      S: {fraction: 0.57, n_units: 5, method: default}
      F: {fraction: 0.43, n_units: 5, method: default}
  - name: pectoralis_major_clavicular
    mass_g: 40.5
    l0_cm: 14.42
    l0t_cm: 0.3
    path_lmax_cm: 19.03
    ur: 0.8
    comments: "PECM1 of Holzbaur, Murray & Delp 2005: L0 14.42 cm, tendon slack 0.3 cm. mass derived: PCSA 364.4 N / 137.4 N/cm^2 = 2.652 cm^2; x L0 14.42 cm x 1.06 g/cm^3 = 40.5 g. path_lmax estimated: 0.956877 x 0.3 + 1.3 x 14.42 = 19.03 cm (fascicle Lmax 1.300 L0). Fibre types: S 0.42 ASSUMED from the ~40 % type I commonly reported for pectoralis major (value not checked against a table)."
    composition:
      S: {fraction: 0.42, n_units: 5, method: default}
      F: {fraction: 0.58, n_units: 5, method: default}
