# conda alternative to `make setup`:
#   conda env create -f environment.yml && conda activate flappy-bc
#   jupyter lab notebooks/        (or: pytest)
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
  - tqdm
  - jupyter
  - jupyterlab>=4.0
  - jupyterlab-slideshow>=0.3.4
  - ipykernel
  - nbformat
  - nbconvert
  - nbclient
  - nbval>=0.11
  - pytest
  - ruff
  - pip
  - pip:
      - sphinx-revealjs>=3
      - jupyter-server-mathjax>=0.2.6
      - playwright>=1.40
      - -e .
