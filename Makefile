# Quick start: `make reproduce` (install + the whole paper), `make test`.
SHELL := /bin/bash
.SHELLFLAGS := -o pipefail -c
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install reproduce test test-e2e test-slurm lint bench clean clean-cache

$(STAMP): requirements.lock pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --quiet --upgrade pip
	$(BIN)/pip install --quiet --quiet -r requirements.lock
	$(BIN)/pip install --quiet --quiet --no-deps -e .
	$(BIN)/python -m slipplan.app.demo  # compiles the numba kernels into their on-disk cache, once (docs/performance.md)
	touch $(STAMP)

install: $(STAMP)

# The console of `make reproduce`: one progress line per job, the messages, the outcome (the full
# log of every run is in .snakemake/log/ and logs/).
NOISE := ^(Job stats:|Select jobs to execute|Execute [0-9]+ jobs|Using shell|Provided cores|Rules claiming|Conda environments|Assuming unrestricted|Using workflow specific profile|Finished jobid|job +count$$|-+ +-+$$|total +[0-9]+$$|[a-z_0-9]+ +[0-9]+$$|\[[A-Z][a-z]{2} [A-Z][a-z]{2} )

reproduce: $(STAMP)
	$(BIN)/snakemake --cores 2 --quiet rules host 2>&1 | grep --line-buffered -vE '$(NOISE)'

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

# The fast suite: unit, property and in-process tests and one small workflow (docs/development.md).
test: $(STAMP) lint
	$(BIN)/python -m pytest -q

# The long suite: whole workflows, kill and resume, damage, command lines, the exhaustive grids.
test-e2e: $(STAMP)
	$(BIN)/python -m pytest -q -m '(e2e or slow) and not smoke and not slurm'

# The study on a real local SLURM cluster (as root): scripts/slurm/{up,down,test}.sh
test-slurm: $(STAMP)
	$(BIN)/pip install --quiet --quiet -r requirements-slurm.lock
	PYTHON=$(BIN)/python bash scripts/slurm/test.sh

# The figures go to docs/measured.json and the table of docs/performance.md (scripts/measured.py).
bench: $(STAMP)
	$(BIN)/python benchmarks/run.py
	$(BIN)/python scripts/measured.py bench benchmarks/results.json

clean:
	rm -rf results logs .snakemake paper_figures/*.png paper_figures/*.pdf report.html

# numba's on-disk cache keys a kernel by its own file only: after editing slip.py, dynamics.py or
# basis.py, the kernels of other files that call them would load stale code. This removes it.
clean-cache:
	find slipplan -name '*.nbi' -delete -o -name '*.nbc' -delete
