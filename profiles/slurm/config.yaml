# Snakemake profile for a SLURM cluster: `snakemake --profile profiles/slurm study`
# Needs the executor plugin: `pip install -e '.[slurm]'` (snakemake-executor-plugin-slurm).
# Every rule only calls slipplan's commands on shared-filesystem paths, so nothing assumes one machine.
executor: slurm
jobs: 50
latency-wait: 60
retries: 1
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "normal"   # set to your cluster's partition
  runtime: 30                 # minutes per job (a study chunk of ~10 runs takes 1-3 min here)
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  study_chunk:
    runtime: 60
