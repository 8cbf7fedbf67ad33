# The workflow's own defaults (Snakemake reads profiles/default/ whenever it runs this Snakefile).
# A job that a kill or Ctrl-C interrupted is run again, so re-running the same command resumes.
rerun-incomplete: true
