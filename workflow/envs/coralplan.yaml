# Conda mirror of environment.lock, for `--sdm conda`; the supported install is
# scripts/install.sh, which uses environment.lock with pip.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -r ../../environment.lock
      - -e ../..
