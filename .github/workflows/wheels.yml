# The wheels of docs/packaging.md on a public CI: the sdist first, then
# cibuildwheel builds from that sdist (as `make dist` does here) on Linux
# x86_64, macOS (Intel and Apple silicon) and Windows x64, and tests each
# wheel with the smoke set on every CPython it serves ([tool.cibuildwheel]
# in pyproject.toml). Not run on the project's own machines (no Docker
# engine, no macOS or Windows there); the Linux half is what make test runs.
name: wheels

on:
  workflow_dispatch:
  pull_request:
  push:
    tags: ["v*"]

jobs:
  sdist:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: python -m pip install "build>=1.2" && python -m build --sdist --outdir dist .
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz

  wheels:
    needs: sdist
    strategy:
      fail-fast: false
      matrix:
        # macos-13: Intel; macos-14: Apple silicon
        os: [ubuntu-latest, macos-13, macos-14, windows-latest]
    runs-on: ${{ matrix.os }}
    steps:
      - uses: actions/download-artifact@v4
        with:
          name: sdist
          path: sdist
      - name: the sdist's file name
        id: sdist
        shell: bash
        run: echo "path=$(ls sdist/ecompass-*.tar.gz)" >> "$GITHUB_OUTPUT"
      - uses: pypa/cibuildwheel@v4.4.0
        with:
          package-dir: ${{ steps.sdist.outputs.path }}
          output-dir: wheelhouse
      - uses: actions/upload-artifact@v4
        with:
          name: wheels-${{ matrix.os }}
          path: wheelhouse/*.whl
