# tsfuzzy-companion: build the book and run the tests in a local .venv.

PY ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

# Pass the nbval sanitizer file only if it exists.
NBVAL_SANITIZE_CFG := tests/nbval_sanitize.cfg
NBVAL_SANITIZE := $(if $(wildcard $(NBVAL_SANITIZE_CFG)),--nbval-sanitize-with $(NBVAL_SANITIZE_CFG))

.PHONY: venv test book lab browser-test format benchmarks study clean

venv: $(STAMP)

$(STAMP): requirements.txt pyproject.toml
	test -x $(VPY) || $(PY) -m venv $(VENV)
	$(VPY) -m pip install -r requirements.txt
	touch $@

# The tests run on TEST_WORKERS processes (pytest-xdist; "auto": one per core). Each
# file, so each notebook with its kernel, stays on one worker (--dist loadfile), and its
# cells run in order. TEST_WORKERS=0 runs them serially in one process. The notebooks,
# the longest files, come first, so that the short test files fill the end of the run.
# The 15 slowest tests (a notebook's cells are tests) are listed at the end.
TEST_WORKERS ?= auto
test: venv
	$(VPY) -m pytest chapters book tests --ignore=tests/browser --nbval --nbval-current-env \
		-p no:cacheprovider $(NBVAL_SANITIZE) -n $(TEST_WORKERS) --dist loadfile --durations=15

# The book executes every notebook on every build, on BOOK_WORKERS processes ("auto":
# one per core; book/_ext/parallel_execution.py, the longest notebooks first), into an
# emptied jupyter-cache that myst-nb then reads. BOOK_WORKERS=0 leaves the execution to
# myst-nb, one notebook after another as Sphinx reads them. A notebook that raises
# fails the build either way.
BOOK_WORKERS ?= auto
book: venv
	rm -rf _build/html _build/.doctrees
	BOOK_WORKERS=$(BOOK_WORKERS) $(VENV)/bin/jupyter-book build . -W --keep-going -n

# JupyterLab from .venv on the repository (file browser opened on chapters/); its
# kernel is the venv's Python, where tsfuzzy is installed (editable). News, update checks
# and the extension manager's PyPI listing are off: the server asks nothing of the
# network (the environment is pinned). As root (CI, containers) it needs --allow-root.
# LAB_ROOT changes the folder served and LAB_ARGS adds options (the browser test serves
# a copy of the notebooks, with --no-browser, a port and a token).
LAB_ROOT ?= .
LAB_ARGS ?=
lab: venv
	$(VENV)/bin/jupyter lab --ServerApp.root_dir=$(LAB_ROOT) --LabApp.default_url=/lab/tree/chapters \
		--LabApp.news_url=None --LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate \
		--LabApp.extension_manager=readonly $(if $(filter 0,$(shell id -u)),--allow-root) \
		$(LAB_ARGS)

# The notebooks' code cells (chapters/, book/) formatted to 88 columns
# (chapters/ruff.toml, extended by book/ruff.toml).
format: venv
	$(VENV)/bin/ruff format chapters/*.ipynb book/*.ipynb

# Every benchmark, recorded in benchmarks/results.json from a clean checkout of HEAD.
benchmarks: venv
	$(VPY) benchmarks/run_all.py

# The model study of chapter 9 (studies/run_study.py): a clean clone of HEAD, on a
# two-worker Dask LocalCluster; resumes an interrupted run at the same commit.
# STUDY_ARGS="--population plants" runs the second population (its own table and
# record), "--slice-only" only the speed-up slice (added to the record as "speedup").
study: venv
	$(VPY) studies/run_study.py $(STUDY_ARGS)

# The built book in headless Chromium (Debian's chromium; run `make book` first), and
# a reader's run of chapter 1 in JupyterLab (`make lab`, tests/browser/test_jupyterlab.py).
# Installs chromium with apt-get when it is missing and we are root (as in CI). The
# three test files run on TEST_WORKERS processes, each file whole on one of them, so
# that the pages of the book and JupyterLab's run go side by side.
browser-test: venv
	command -v chromium >/dev/null || { [ "$$(id -u)" = 0 ] && apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } || \
		{ echo "install Debian's chromium (apt-get install chromium)"; exit 1; }
	$(VPY) -m pytest tests/browser -p no:cacheprovider -q -n $(TEST_WORKERS) --dist loadfile \
		--durations=10

clean:
	rm -rf _build
