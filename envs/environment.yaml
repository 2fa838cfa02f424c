# Conda environment for users who have conda; the same pins as the tested pip
# path (envs/requirements.txt), installed by pip inside a conda Python 3.11.
#   conda env create -f envs/environment.yaml && conda activate mrcascade
#   pip install --no-deps --no-build-isolation -e .
name: mrcascade
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r requirements.txt
