# Robust tuning of the HOSM gain and the observer's process noise, for Eq. 12 and
# the quasi-continuous law, over 20 seeds (lamost-mount-sweep, docs/sweeps.md).
name: hosm_tuning
base: {duration_s: 6.0, settle_s: 2.0}
grid:
  hosm_law: [levant, quasi_continuous]
  hosm_gain: [12.0, 18.0, 24.0, 36.0, 48.0]
  process_noise: [0.3, 3.0, 30.0]
seeds: 20
references: [sine]
pareto_by: [hosm_law]
