# conda alternative to the venv of `make setup` (README, Quickstart):
#   conda env create -f environment.yml && conda activate flappy-bc
#   make lab ENV=active           make test ENV=active
name: flappy-bc
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pytorch>=2.4
  - pytorch-cpu  # conda-forge's metapackage that selects the CPU build
  - gymnasium>=1.0
  - numpy>=1.24
  - matplotlib>=3.7
  - ipywidgets>=8.0
  - anywidget>=0.9  # fb.widgets.fly
  - tqdm
  - jupyter
  - jupyterlab>=4.0
  - ipykernel
  - nbformat
  - nbconvert
  - nbclient
  - nbval>=0.11
  - nbgrader>=0.9.6
  - pytest
  - pytest-xdist>=3.5  # make test and make check run on every core
  - ruff
  - pip
  - pip:
      - jupyterlab-slideshow>=0.3.4
      - sphinx-revealjs>=3
      - jupyter-server-mathjax>=0.2.6
      - playwright>=1.40
      - -e .
