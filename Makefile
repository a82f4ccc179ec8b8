# The README's commands. `make lab` opens the series, `make test` runs every test.
# Both first build .venv (once, and again when pyproject.toml changes).

PYTHON ?= python3
VENV ?= .venv
# Pinned so that a fresh machine installs a known CPU-capable build; override it
# for another platform, for example: make setup TORCH="torch"
TORCH ?= torch==2.13.0
BIN := $(VENV)/bin

.PHONY: setup lab test lint execute figures exercises course bench clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet "$(TORCH)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $@

# JupyterLab refuses to run as root unless told; containers and CI machines often are root.
LAB_FLAGS := $(if $(filter 0,$(shell id -u)),--allow-root,)

lab: setup            ## open the series in JupyterLab
	$(BIN)/jupyter lab $(LAB_FLAGS) notebooks/

test: setup           ## unit tests, checker tests, notebook sync, nbval over every notebook
	$(BIN)/python -m ruff check flappy tests benchmarks
	$(BIN)/python -m pytest

lint: setup
	$(BIN)/python -m ruff check flappy tests benchmarks

execute: setup        ## re-execute every lecture notebook in place, then refresh the student copies (edits kept)
	$(BIN)/jupyter nbconvert --to notebook --execute --inplace --ExecutePreprocessor.record_timing=False \
		notebooks/[0-9]*.ipynb
	$(BIN)/python -m flappy.exercises

figures: setup        ## regenerate figures/
	$(BIN)/python -m flappy.figures

exercises: setup      ## regenerate the student copies in notebooks/exercises/ (a student's edited copies are kept)
	$(BIN)/python -m flappy.exercises

course: setup         ## write the nbgrader course into course/ (ignored by git); see docs/nbgrader.md
	$(BIN)/python -m flappy.exercises --nbgrader course

bench: setup          ## the timings the README quotes
	$(BIN)/python benchmarks/bench_bc.py
	$(BIN)/python benchmarks/bench_step.py
	$(BIN)/python benchmarks/bench_demos.py
	$(BIN)/python benchmarks/bench_flow.py

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache
