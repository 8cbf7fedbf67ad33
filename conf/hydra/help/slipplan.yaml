# `slipplan --help` (Hydra's app help template): what the command does, examples, the config groups.
app_name: slipplan
header: |-
  slipplan: plan the torques that drive a slipping two-wheeled robot to a target pose
  (Zadarnowska 2016: ECSA with task priority, a damped variant, or the optimum in the same basis).
  One run stores its trajectory, iterations and summary as Parquet under output_root.
footer: |-
  Print the whole config with `slipplan --cfg job` (add `--package planner` for one section);
  every key and its allowed range: docs/configuration.md. Hydra's own flags: `slipplan --hydra-help`.
template: |-
  ${hydra.help.header}

  Examples:
    slipplan experiment=fig3                                   one of the paper's runs (results/single/)
    slipplan surface=snow scenario.T=6 objective=energy         a run of your own
    slipplan experiment=obstacle_park planner.method=optimal    around a disc (scenario.obstacles, objective.margin)
    slipplan -m surface=snow,ice basis.order=2,3 output_root=results/my_study
                                                               every combination; ends with results/my_study/summary.parquet

  Config groups (choose one option each, e.g. surface=snow):
  $APP_CONFIG_GROUPS
  Frequent keys: scenario.T, scenario.target, basis.order, planner.method (ecsa | robust | optimal),
  planner.decay, planner.tol, planner.stop_rule (first | secondary), planner.integrator, output_root.

  Switches (how the command runs; they change no run and no run_id):
    -v, --verbose (verbose=true)   every iteration on the console, not one line per run
    strict=true                    exit 3 unless every run converged (default: 0 once every run is stored)
  A run already stored and sound under output_root is skipped: the same command resumes after Ctrl-C.
  Exit codes: 0 every run stored, 1 an I/O error, 2 a config error, 3 strict and not converged, 130 Ctrl-C.

  ${hydra.help.footer}
