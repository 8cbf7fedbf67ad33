# slipplan-track's root config: one closed loop of a stored plan,
#   slipplan-track plan=results/runs/<run_id> controller=tvlqr truth.surface=snow truth.mass_factor=1.1
# and the mismatch matrix of `snakemake --cores 2 tracking` (the `matrix` section below).
# The `tracking` and `truth` sections and each controller's settings take their defaults from the
# core's dataclasses (slipplan/tracking/options.py, truth.py, controllers/*.py), and
# matrix.controllers (every registered controller, in the registry's order) from
# slipplan/tracking/controllers/__init__.py; see them all with
#   slipplan-track --cfg
# truth.plant=mujoco drives the robot in MuJoCo instead of slipplan's model, with the settings
# truth.mujoco.* (friction, contact, time step: slipplan/tracking/mujoco/options.py, docs/tracking.md)
defaults:
  - track_schema
  - controller: learning
  - _self_

plan: ???  # a stored run directory: results/runs/<run_id> (its config.yaml and summary.parquet)
output_root: results/tracking/single
# the robust planner's run of each cell's plannability (docs/tracking.md), one JSON file per run,
# shared by the matrix's chunks and kept across an interrupt (null: kept in memory only)
plannable_cache: results/tracking/plannable

matrix:  # each mismatch alone, on every paper plan; noise-free, then one noisy run per seed
  surfaces: [asphalt_dry, asphalt_wet, concrete_dry, cobblestones_dry, cobblestones_wet, snow, ice]
  mass_factor: [0.9, 1.1, 1.2]
  lateral_attenuation: [0.90, 0.95]
  c1_factor: [0.9, 1.1]
  contact_speed_eps: [1.0e-9, 1.0e-7]
  position_noise: 0.01  # m
  heading_noise: 0.008726646259971648  # rad (0.5 degrees)
  seeds: [1, 2]
  trials: 3  # trials of the learning controller on each noise-free cell (each re-planned on the last one's model)
