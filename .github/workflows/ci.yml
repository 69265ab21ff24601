# CI on GitHub: the one entry point used everywhere, .ci/run (unit tests and nbval, the
# -W -n book build, the browser tests of the book and of JupyterLab).
# The job runs in Debian 12 with Python 3.11, as root, like the project's own machines:
# `make browser-test` (called by .ci/run) installs Debian's chromium with apt-get.
# On a push to main, once .ci/run has passed, the HTML book it built (_build/html) is
# published with GitHub Pages (the repository's Pages source must be "GitHub Actions").
name: ci

on:
  push:
  pull_request:

permissions:
  contents: read

jobs:
  ci:
    runs-on: ubuntu-latest
    container: python:3.11-bookworm
    timeout-minutes: 90
    steps:
      - uses: actions/checkout@v4
      # pip's downloads, between runs (the container's HOME is /github/home)
      - uses: actions/cache@v4
        with:
          path: ~/.cache/pip
          key: pip-${{ hashFiles('requirements.txt', 'pyproject.toml') }}
      - run: .ci/run
      - if: github.event_name == 'push' && github.ref == 'refs/heads/main'
        uses: actions/upload-pages-artifact@v3
        with:
          path: _build/html

  deploy:
    needs: ci
    if: github.event_name == 'push' && github.ref == 'refs/heads/main'
    runs-on: ubuntu-latest
    permissions:
      pages: write
      id-token: write
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
