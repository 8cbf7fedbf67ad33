# Hydra's submitit launcher on a SLURM cluster: `slipplan -m hydra/launcher=slurm surface=snow,ice ...`
# Needs the optional dependencies: `pip install -e '.[slurm]'`. Each job runs one slipplan run and
# writes results/runs/<run_id>/ on the shared filesystem, as a local run does.
# Override per command line, e.g. hydra.launcher.partition=normal hydra.launcher.timeout_min=60.
defaults:
  - submitit_slurm

partition: null          # null: the cluster's default partition
timeout_min: 30          # minutes per run (a study run takes 0.1-60 s here)
cpus_per_task: 1
mem_gb: 2
tasks_per_node: 1
nodes: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
