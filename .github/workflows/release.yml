# Wheels and an sdist for every push and pull request; on a tag v*, published to PyPI by trusted
# publishing (no token: PyPI trusts this repository's workflow, environment "pypi").
# The wheels: [tool.cibuildwheel] in pyproject.toml, each tested (the suite without the slow tests)
# in a fresh environment before it is kept.
name: release

on:
  push:
    branches: [main]
    tags: ["v*"]
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

jobs:
  wheels:
    name: wheels (${{ matrix.os }})
    runs-on: ${{ matrix.os }}
    strategy:
      fail-fast: false
      matrix:
        # Native runners for both architectures: no emulation.
        os: [ubuntu-24.04, ubuntu-24.04-arm]
    steps:
      - uses: actions/checkout@v4
      - uses: pypa/cibuildwheel@v4.4.0
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-${{ matrix.os }}
          path: wheelhouse/*.whl

  sdist:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: the sdist, and a wheel built from it that installs and runs the main job
        run: |
          python -m pip install build
          python -m build --sdist
          python -m pip wheel dist/*.tar.gz --no-deps -w sdist-wheel
          python -m venv /tmp/bare
          /tmp/bare/bin/pip install --only-binary=:all: sdist-wheel/*.whl
          /tmp/bare/bin/telesar reproduce --out /tmp/out
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz

  publish:
    if: github.event_name == 'push' && startsWith(github.ref, 'refs/tags/v')
    needs: [wheels, sdist]
    runs-on: ubuntu-24.04
    environment: pypi
    permissions:
      id-token: write  # trusted publishing
    steps:
      - uses: actions/download-artifact@v4
        with:
          path: dist
          merge-multiple: true
      - uses: pypa/gh-action-pypi-publish@release/v1
