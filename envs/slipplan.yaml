# The software of every rule, for `snakemake --sw-deployment-method conda` on a cluster.
# (`make reproduce` installs the same pinned packages into .venv instead.)
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../requirements.lock
      - -e ..
