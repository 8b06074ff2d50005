# Peak force and rise time of the biceps long head against its slow-type (S) fraction.
# Run: vm-studio sweep examples/study_biceps_composition.yaml --output biceps_composition
# or:  python examples/study_biceps_composition.py (runs it and draws the figure). docs/studies.md.
format: vm-studio-study
version: 1
comments: >
  Isometric tetanus of biceps_long near its optimal length (path 0.39 m): full activation from 0.1 s for
  0.6 s. The S fraction goes from 0 to 1 in steps of 0.05; the F type takes the rest (balance), both
  keep their 5 units. Both natural recruitment variants of Virtual Muscle are compared.
muscle_database: ../databases/human_arm.yaml
muscles: [biceps_long]
duration_s: 0.7
dt_s: 0.001
inputs:
  activation: {shape: step, time_s: 0.1, before: 0.0, after: 1.0}
  path_length_m: 0.39
parameters:
  - {name: composition.S.fraction, lower: 0.0, upper: 1.0, n: 21, balance: F}
  - {name: recruitment_mode, values: [natural, natural_continuous]}
design: grid
chunk_size: 8
metrics: {rise_time_onset_s: 0.1}
traces: {decimate: 5, signals: [force_n]}
