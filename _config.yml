# Jupyter Book 1 (jupyter-book==1.0.4.post1) configuration.
# Build from the repository root:  jupyter-book build . -W --keep-going -n

title: tsfuzzy companion
author: tsfuzzy-companion contributors
copyright: "2026"

# Only pages listed in _toc.yml are built; the rest of the repository is not a source.
only_build_toc_files: true
exclude_patterns:
  - .venv
  - _build
  - README.md
  - benchmarks
  - tests
  - tsfuzzy
  - "**.ipynb_checkpoints"

execute:
  # Every notebook is executed on every build, on all cores: book/_ext/parallel_execution.py
  # empties the jupyter-cache (_build/.jupyter_cache) at the start of each build and
  # executes every notebook into it in a pool of BOOK_WORKERS processes (default: one per
  # core); myst-nb's "cache" mode then reads the outputs from there. The cache alone,
  # keyed on code cells, would not notice changes inside the tsfuzzy package: it is
  # never kept from one build to the next. (With "force" myst-nb executes the notebooks
  # itself, one after another, and the extension does nothing.)
  execute_notebooks: cache
  # A cell's limit, to stop a hung kernel, not a speed target: the longest cells take
  # about 100 s on a quiet two-core machine and were seen to pass 300 s when the
  # machine was shared (benchmarks/ measures speed).
  timeout: 1200

# MyST syntax extensions. In Jupyter Book 1 this list lives under `parse:` and
# REPLACES the default list (colon_fence, dollarmath, linkify, substitution, tasklist).
parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - html_image

bibtex_bibfiles:
  - book/references.bib

html:
  use_repository_button: false
  # A favicon of our own: without one every page logs a 404 for /favicon.ico.
  favicon: book/_static/favicon.png

sphinx:
  extra_extensions:
    - sphinx_proof
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  local_extensions:
    # Copies MathJax into the HTML output: equations render with no network.
    offline_mathjax: book/_ext
    # Removes a doubled sphinx-thebe script that raises a console error.
    dedupe_scripts: book/_ext
    # Lets docstrings refer to tsfuzzy.design_global etc. (the names users type).
    tsfuzzy_refs: book/_ext
    # Executes the notebooks in parallel into an emptied jupyter-cache (see execute:).
    parallel_execution: book/_ext
    # The report's verdicts as badges, its tables in three columns (the evidence below
    # each claim), and the {verdict-summary} directive counting them at build time.
    verdicts: book/_ext
    # The bibliography's labels: alpha, without the "ed" of the paper's year "undated".
    bib_labels: book/_ext
  config:
    # A notebook that raises fails the build instead of only warning.
    nb_execution_raise_on_error: true
    bibtex_reference_style: author_year
    bibtex_default_style: tsfuzzy_alpha
    # Chapters cite with {footcite} and end with {footbibliography} (per-chapter
    # references without duplicate citations). myst-parser 3 checks footnote references
    # before sphinxcontrib-bibtex has added their definitions and warns about each one
    # ("No footnote definitions found for label: 'footcite-...'"); the rendered footnotes
    # are correct (the browser test checks every link and anchor). The book writes no
    # MyST footnotes of its own, so that check is switched off.
    suppress_warnings:
      - myst.footnote
    # No horizontal rule before footnotes: the footnotes are the bibliography's, and
    # the rule would end the document ("Document may not end with a transition").
    myst_footnote_transition: false
    numfig: true
    # book/_static/tsfuzzy.css: code cells (formatted to 88 columns) fit their box at a
    # 1280-pixel window, and long output lines wrap (tests/browser/test_book_html.py).
    html_static_path: [book/_static]
    html_css_files: [tsfuzzy.css]  # verdicts.css is added by book/_ext/verdicts.py
    # Markdown produced by code cells (IPython.display.Markdown) is parsed as MyST,
    # so tables built in code render as tables.
    nb_render_markdown_format: myst
    # API reference from the numpy-style docstrings of tsfuzzy.
    autodoc_typehints: none
    autodoc_member_order: bysource
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    # Shapes such as "(r, n, n) array_like" are documentation, not class names:
    # render them as text instead of cross-references (which -n would flag).
    napoleon_use_param: false
    napoleon_use_rtype: false
    napoleon_use_ivar: false
    # Types in docstrings ("(r, n) ndarray", "dict of str to float") are prose; only
    # references into tsfuzzy itself are checked by -n.
    # References into scipy/numpy/cvxpy cannot resolve offline (no intersphinx inventory).
    nitpick_ignore_regex:
      - ["py:class", '(?!tsfuzzy\.).*']
      - ["py:(func|meth|obj|mod|data|exc)", '(scipy|numpy|cvxpy|matplotlib|concurrent)(\..*)?']
