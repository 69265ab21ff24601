# CI on GitHub: the one entry point used everywhere, .ci/run (unit tests and nbval, the
# -W -n book build, the browser tests of the book and of JupyterLab).
# The job runs in Debian 12 with Python 3.11, as root, like the project's own machines:
# `make browser-test` (called by .ci/run) installs Debian's chromium with apt-get.
name: ci

on:
  push:
  pull_request:

jobs:
  ci:
    runs-on: ubuntu-latest
    container: python:3.11-bookworm
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      - run: .ci/run
