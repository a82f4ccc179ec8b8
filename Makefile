# The README's commands. `make lab` opens the series, `make test` runs every test.
# Both first build .venv (once, and again when pyproject.toml changes); with ENV=active they
# use the active environment instead (a conda env built from environment.yml).

PYTHON ?= python3
VENV ?= .venv
# Pinned so that a fresh machine installs a known CPU-capable build; override it
# for another platform, for example: make setup TORCH="torch"
TORCH ?= torch==2.13.0
# On a Linux laptop, PyPI's torch is the CUDA build (several GB of nvidia-* wheels). PyTorch's own index
# has the CPU build (about 200 MB): make setup TORCH_INDEX=https://download.pytorch.org/whl/cpu
TORCH_INDEX ?=
TORCH_INDEX_FLAGS := $(if $(TORCH_INDEX),--index-url $(TORCH_INDEX),)
ENV ?= venv
ifeq ($(ENV),active)
BIN := $(patsubst %/,%,$(dir $(shell command -v python)))
SETUP :=
else
BIN := $(VENV)/bin
SETUP := setup
endif

.PHONY: setup lab test check lint execute figures controls exercises course slides bench clean

# The series' fixes to the live deck (flappy/labextension/README.md): linked, so that a checkout's edits apply.
DECK_EXTENSION := $(VENV)/share/jupyter/labextensions/flappy-deck

setup: $(VENV)/.installed $(DECK_EXTENSION)

# JupyterLab's settings for this environment only (not the user's): no news or update pop-ups over the slides,
# and Alt+R starts or stops the deck (jupyterlab-slideshow's "Toggle Deck" button).
LAB_OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json
# The server's: notebooks reach the deck without slide_type "-", which it would hide (see flappy/live_deck.py).
SERVER_CONFIG := $(VENV)/etc/jupyter/jupyter_server_config.json

$(VENV)/.installed: pyproject.toml
	@echo "== building $(VENV): pip, then $(TORCH) (the largest download), then the series and its tools"
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade --progress-bar on pip
	$(BIN)/python -m pip install --progress-bar on $(TORCH_INDEX_FLAGS) "$(TORCH)"
	$(BIN)/python -m pip install --progress-bar on -e ".[dev]"
	@# the slideshow tool this replaced, in a .venv built before: its MathJax extension shows as broken
	$(BIN)/python -m pip uninstall -y -q jupyterlab_rise jupyterlab-mathjax3 2>/dev/null || true
	mkdir -p $(dir $(LAB_OVERRIDES))
	printf '%s\n' '{"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": false},' \
		'"@jupyterlab/shortcuts-extension:shortcuts": {"shortcuts": [' \
		'{"command": "deck:toggle", "keys": ["Alt R"], "selector": ".jp-Notebook"}]}}' > $(LAB_OVERRIDES)
	mkdir -p $(dir $(SERVER_CONFIG))
	printf '%s\n' '{"ServerApp": {"contents_manager_class": "flappy.live_deck.DeckContentsManager"}}' > $(SERVER_CONFIG)
	touch $@

$(DECK_EXTENSION): | $(VENV)/.installed
	mkdir -p $(dir $@)
	ln -sfn $(CURDIR)/flappy/labextension $@

# JupyterLab refuses to run as root unless told; containers and CI machines often are root.
LAB_FLAGS := $(if $(filter 0,$(shell id -u)),--allow-root,)

lab: $(SETUP)            ## open the series in JupyterLab
	$(BIN)/jupyter lab $(LAB_FLAGS) notebooks/

# One pytest-xdist worker per core; pyproject.toml's --dist loadgroup keeps each notebook in one worker.
WORKERS ?= auto

test: $(SETUP)           ## everything: unit and checker tests, nbval over every notebook, the browser, real nbgrader
	$(BIN)/python -m ruff check flappy tests benchmarks
	$(BIN)/python -m pytest -n $(WORKERS)

check: $(SETUP)          ## the inner loop (under a minute): ruff, then the tests of the package and the checkers
	$(BIN)/python -m ruff check flappy tests benchmarks
	$(BIN)/python -m pytest -n $(WORKERS) -m "not slow" tests

lint: $(SETUP)
	$(BIN)/python -m ruff check flappy tests benchmarks

execute: $(SETUP)        ## re-execute every lecture notebook in place, then refresh the student copies (edits kept)
	TQDM_DISABLE=1 $(BIN)/jupyter nbconvert --to notebook --execute --inplace --ExecutePreprocessor.record_timing=False \
		notebooks/[0-9]*.ipynb
	$(BIN)/python -m flappy.exercises

figures: $(SETUP)        ## regenerate figures/
	$(BIN)/python -m flappy.figures

controls: $(SETUP)       ## re-measure measurements/controls.json: every control over seeds 0-4 (~50 min, 27 of them course_recipe)
	TQDM_DISABLE=1 $(BIN)/python -m flappy.controls

exercises: $(SETUP)      ## regenerate the student copies in notebooks/exercises/ (a student's edited copies are kept)
	$(BIN)/python -m flappy.exercises

course: $(SETUP)         ## write the nbgrader course into course/ (ignored by git); see docs/nbgrader.md
	$(BIN)/python -m flappy.exercises --nbgrader course

slides: $(SETUP)         ## one offline reveal.js deck per lecture notebook in slides/ (from the committed outputs)
	$(BIN)/python -m flappy.slides slides

bench: $(SETUP)          ## the timings the README quotes
	$(BIN)/python benchmarks/bench_bc.py
	$(BIN)/python benchmarks/bench_demos.py
	$(BIN)/python benchmarks/bench_flow.py

clean:
	rm -rf $(VENV) results slides .pytest_cache .ruff_cache
