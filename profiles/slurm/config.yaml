# Snakemake profile for a SLURM cluster: `snakemake --profile profiles/slurm` (add a target, e.g. study).
# Needs the optional dependencies: `pip install -e '.[slurm]'` (snakemake-executor-plugin-slurm 2.8.0).
# Rules only call slipplan's commands on shared-filesystem paths, so nothing assumes one machine.
# Tested on a real single-node cluster (scripts/slurm/up.sh, `make test-slurm`), without accounting.
executor: slurm
jobs: 50
latency-wait: 60
retries: 0
printshellcmds: true
# The plugin asks sacct for job states whenever the binary exists; without slurmdbd sacct fails and the
# plugin waits forever on finished jobs. squeue works with and without accounting, provided finished
# jobs stay listed long enough: the cluster's MinJobAge must be >= 3 x the first status delay below
# (scripts/slurm/up.sh sets 300 s). On a cluster with accounting you may use `sacct` instead.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 20
# Resources of every job; override any with --default-resources / --set-resources on the command line.
# No slurm_partition: jobs go to the cluster's default partition (add slurm_partition: NAME to pick one).
default-resources:
  runtime: 30                 # minutes per job (a study chunk of ~20 runs takes 0.5-2 min here)
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  sweep_chunk:
    runtime: 60
# Each job is a new process (~3 s of imports): the Snakefile already groups runs into jobs
# (paper_jobs=3; a study runs in study_chunks jobs, 2 by default): on a cluster, raise study_chunks,
# e.g. `--config study_chunks=24`.
