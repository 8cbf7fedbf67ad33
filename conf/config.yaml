# slipplan's root config: `slipplan experiment=fig3`, `slipplan -m surface=snow,ice basis.order=2,3`.
defaults:
  - slipplan_schema
  - robot: pioneer2dx
  - surface: asphalt_dry
  - scenario: fig_park
  - objective: none
  - basis: fourier2
  - planner: default
  - _self_
  - experiment: null
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: disabled
  - override hydra/help: slipplan

hydra:
  run:
    dir: .
  sweep:
    dir: ${output_root}/.hydra
    subdir: ${hydra.job.num}
  output_subdir: null
  job:
    chdir: false
  callbacks:
    summary:
      _target_: slipplan.app.callbacks.MultirunSummary
