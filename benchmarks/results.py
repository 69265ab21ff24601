"""The record of a benchmark run, ``benchmarks/results.json``: its layout, reading, showing.

Written by ``run_all.py``; read by the book's pages (``book/benchmarks.ipynb``), which
render one section per study from that study's record. The layout::

    {"schema": 2,
     "run": {...},                  # the run as a whole: RUN_FIELDS
     "studies": {"sweep": {...},    # one record per study, in the order they ran:
                 ...}}              # STUDY_FIELDS, then the study's own figures

A study is a script of ``benchmarks/`` with ``run() -> dict`` (its figures, JSON types,
no absolute path) and ``report(record)`` (prints them); ``run_all.STUDIES`` lists them.
Adding one: write the script, add it to ``run_all.STUDIES``, and give it a section on the
page that shows it (a study without a section is listed on the Benchmarks page as such).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

SCHEMA = 2
RUN_FIELDS = ("date", "commit", "checkout", "platform", "cpu", "cpu_count", "python",
              "packages", "load_average_at_start", "load_average_at_end", "total_s")
STUDY_FIELDS = ("script", "commit", "started", "benchmark_s", "load_average_before",
                "load_average_after")
# what an absolute path of a machine looks like inside a recorded string
_ABSOLUTE = re.compile(r"(?:^|[\s'\"=(:])(/[\w.+-]+/[\w.+-]+|[A-Za-z]:\\)")


def record_path(name: str = "results.json") -> Path:
    """The path of a record of ``benchmarks/`` (``results.json`` by default).

    The folder is that of this module, so the answer does not depend on the working
    directory: the book's pages run from ``book/`` (book build, nbval) or from the
    repository root, and ``run_all.py`` builds the book in a clean clone, whose pages read
    the clone's record.

    Parameters
    ----------
    name : str
        The file's name in ``benchmarks/``, e.g. ``"results_before_issue13.json"``.

    Returns
    -------
    Path
        An absolute path to an existing file.

    Raises
    ------
    ValueError
        If ``name`` is not a bare file name (it holds a folder, or is empty).
    FileNotFoundError
        If there is no such file in ``benchmarks/``.

    Examples
    --------
    >>> record_path().relative_to(record_path().parents[1]).as_posix()
    'benchmarks/results.json'
    """
    if not isinstance(name, str) or not name or Path(name).name != name:
        raise ValueError(f"name: expected a file name in benchmarks/, got {name!r}")
    path = Path(__file__).resolve().with_name(name)
    if not path.is_file():
        raise FileNotFoundError(f"benchmarks/{name} not found (looked for {path})")
    return path


def absolute_paths(value) -> list[str]:
    """Every string in ``value`` (nested dicts and lists) that holds an absolute path.

    Parameters
    ----------
    value : object
        A JSON value: dict, list, str, number, bool or None.

    Examples
    --------
    >>> absolute_paths({"a": ["ok", "log in /tmp/x/y"], "b": 1})
    ['log in /tmp/x/y']
    """
    if isinstance(value, str):
        return [value] if _ABSOLUTE.search(value) else []
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, list):
        return [s for v in value for s in absolute_paths(v)]
    return []


def validate(results: dict) -> dict:
    """Check the layout of a results record; return it unchanged.

    Parameters
    ----------
    results : dict
        The parsed ``results.json``.

    Examples
    --------
    >>> validate(load())["schema"]
    2
    """
    if not isinstance(results, dict) or results.get("schema") != SCHEMA:
        raise ValueError(f"results: expected a dict with schema {SCHEMA}, got "
                         f"{results.get('schema') if isinstance(results, dict) else results!r}")
    missing = [k for k in RUN_FIELDS if k not in results.get("run", {})]
    if missing:
        raise ValueError(f"results['run'] lacks {missing}")
    studies = results.get("studies")
    if not isinstance(studies, dict) or not studies:
        raise ValueError("results['studies']: expected a non-empty dict of study records")
    for name, study in studies.items():
        missing = [k for k in STUDY_FIELDS if k not in study]
        if missing:
            raise ValueError(f"results['studies'][{name!r}] lacks {missing}")
    paths = absolute_paths(results)
    if paths:
        raise ValueError(f"results hold absolute paths of a machine: {paths[:3]}")
    return results


def load(path: Path | str | None = None) -> dict:
    """Read and validate ``results.json`` (:func:`record_path` when no path is given).

    Parameters
    ----------
    path : Path or str, optional
        The file to read.

    Examples
    --------
    >>> {"sweep", "scaling", "book_build"} <= set(load()["studies"])
    True
    """
    path = record_path() if path is None else Path(path)
    return validate(json.loads(path.read_text(encoding="utf-8")))


def markdown_table(header: Sequence[str], rows: Iterable[Sequence], align: str = "") -> str:
    """A Markdown table; ``align`` has one letter per column, ``l`` or ``r`` (default r).

    Parameters
    ----------
    header : sequence of str
        The column titles.
    rows : iterable of sequences
        The cells, one sequence per row, already formatted or converted with ``str``.
    align : str
        ``"l"`` or ``"r"`` for each column; missing letters mean ``"r"``.

    Examples
    --------
    >>> print(markdown_table(["x", "y"], [[1, "a"]], align="rl"))
    | x | y |
    |---:|:---|
    | 1 | a |
    """
    header = list(header)
    if any(a not in "lr" for a in align) or len(align) > len(header):
        raise ValueError(f"align: expected at most {len(header)} letters l or r, got {align!r}")
    align = align.ljust(len(header), "r")
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join(":---" if a == "l" else "---:" for a in align) + "|"]
    for row in rows:
        row = list(row)
        if len(row) != len(header):
            raise ValueError(f"rows: expected {len(header)} cells, got {row!r}")
        lines.append("| " + " | ".join(str(c) for c in row) + " |")
    return "\n".join(lines)


def study_note(study: dict, run: dict | None = None) -> str:
    """One sentence on when a study ran, how long it took and how busy the machine was.

    Parameters
    ----------
    study : dict
        The study's record.
    run : dict, optional
        The run's record: the commit is named only where the study's differs from it.

    Examples
    --------
    >>> study_note({"script": "benchmarks/sweep.py", "commit": "0123456789abcdef",
    ...             "started": "2026-12-13 18:24 UTC", "benchmark_s": 1.1,
    ...             "load_average_before": [0.16, 0.6, 1.4],
    ...             "load_average_after": [0.2, 0.6, 1.4]})
    '`benchmarks/sweep.py`, started 2026-12-13 18:24 UTC, took 1 s; load average 0.16 before, 0.20 after; commit `0123456789`.'
    """
    text = (f"`{study['script']}`, started {study['started']}, took "
            f"{study['benchmark_s']:.0f} s; load average "
            f"{study['load_average_before'][0]:.2f} before, "
            f"{study['load_average_after'][0]:.2f} after")
    if run is None or study["commit"] != run["commit"]:
        text += f"; commit `{study['commit'][:10]}`"
    return text + "."
