"""The study's tidy table: one row per model, method, alpha and phi (:data:`~tsfuzzy.paper.study.config.COLUMNS`),
written and read as CSV (gzip for ``.gz``), and the verdicts that changed between two."""

from __future__ import annotations

import csv
import gzip
import io
import math
import os
from collections import Counter
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

from .config import COLUMNS

__all__ = [
    "model_key",
    "read_rows",
    "row_key",
    "verdict_changes",
    "write_rows",
]


def _format(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return "" if math.isnan(value) else format(value, ".6g")
    return str(value)


def _parse(kind: type, text: str) -> Any:
    if text == "":
        return math.nan if kind is float else None
    return kind(text)


def _open(path: Path, mode: str) -> Any:
    if path.suffix == ".gz":
        return gzip.open(path, mode + "t", newline="", encoding="utf-8")
    return open(path, mode, newline="", encoding="utf-8")


def write_rows(path: str | os.PathLike, rows: Iterable[dict], *,
               append: bool = False) -> None:
    """Write rows to a CSV file (gzip-compressed if the name ends in ``.gz``).

    Parameters
    ----------
    path : path-like
    rows : iterable of dict
        With the keys of :data:`~tsfuzzy.paper.study.config.COLUMNS`.
    append : bool, optional
        Append to an existing file (its header is not written again). The rows are
        written in one call and flushed to the disk, so that an interrupted run leaves
        whole models or a last line cut short, which :func:`~tsfuzzy.paper.study.table.read_rows` drops.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import COLUMNS, read_rows, write_rows
    >>> row = dict.fromkeys(COLUMNS)
    >>> row.update(seed=0, r=2, n=2, m=1, method="quadratic", kind="grid",
    ...            verdict="feasible", margin=-0.25)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rows.csv.gz"
    >>> write_rows(path, [row])
    >>> back = read_rows(path)[0]
    >>> back["verdict"], back["margin"], back["alpha"]
    ('feasible', -0.25, nan)
    """
    path = Path(path)
    new = not (append and path.exists() and path.stat().st_size > 0)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    if new:
        w.writerow(COLUMNS)
    for row in rows:
        w.writerow([_format(row.get(k)) for k in COLUMNS])
    with _open(path, "w" if new else "a") as f:
        f.write(buf.getvalue())
        f.flush()
        if hasattr(f, "fileno"):
            try:
                os.fsync(f.fileno())
            except (OSError, io.UnsupportedOperation):
                pass


def read_rows(path: str | os.PathLike, *, earlier: bool = False) -> list[dict]:
    r"""The rows of a study table, typed as :data:`~tsfuzzy.paper.study.config.COLUMNS` (empty numbers as nan).

    A last line without its newline (a write cut short) is dropped. A row recorded
    before the verdict ``"no_margin"`` existed (``verdict`` ``"infeasible"`` with
    ``certificate`` ``"bounded"``) reads as ``"no_margin"``: the same proof (no point
    with the acceptance margin), in the word it has now.

    Parameters
    ----------
    path : path-like
    earlier : bool, optional
        Also read a table of an earlier schema, whose columns are some of
        :data:`~tsfuzzy.paper.study.config.COLUMNS` in the same order (such as the
        tables written before ``certificate`` and ``farkas_eps`` existed); the missing
        columns are nan (numbers) or None (strings).

    Returns
    -------
    list of dict

    Raises
    ------
    ValueError
        If the header is not :data:`~tsfuzzy.paper.study.config.COLUMNS` (nor, with ``earlier``, an ordered subset of
        it) or a value does not parse.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from tsfuzzy.paper.study import read_rows
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "other.csv"
    >>> _ = path.write_text("a,b\n1,2\n")
    >>> read_rows(path)
    Traceback (most recent call last):
        ...
    ValueError: other.csv: the columns are ['a', 'b'], expected [...]
    """
    path = Path(path)
    with _open(path, "r") as f:
        text = f.read()
    if text and not text.endswith("\n"):
        text = text[:text.rfind("\n") + 1]
    reader = csv.reader(io.StringIO(text))
    header = next(reader, None)
    if header is None:
        return []
    subset = [k for k in COLUMNS if k in header]
    if tuple(header) != tuple(COLUMNS) and not (earlier and subset == list(header)):
        raise ValueError(f"{path.name}: the columns are {header}, expected {list(COLUMNS)}")
    types = [(k, COLUMNS[k]) for k in header]
    missing = {k: (math.nan if t is float else None) for k, t in COLUMNS.items()
               if k not in header}
    rows = []
    for i, values in enumerate(reader, start=2):
        if len(values) != len(header):
            raise ValueError(f"{path.name}, line {i}: {len(values)} values, expected "
                             f"{len(header)}")
        try:
            row = dict(missing)
            row.update({k: _parse(t, v) for (k, t), v in zip(types, values)})
            if row["verdict"] == "infeasible" and row["certificate"] == "bounded":
                row["verdict"] = "no_margin"  # the bounded certificate's word
            rows.append({k: row[k] for k in COLUMNS})
        except ValueError as err:
            raise ValueError(f"{path.name}, line {i}: {err}") from None
    return rows


def verdict_changes(before: Sequence[dict], after: Sequence[dict]) -> Counter:
    """How the verdicts of the same rows (by :func:`~tsfuzzy.paper.study.table.row_key`) of two runs differ.

    Parameters
    ----------
    before, after : sequences of dict
        Rows of two study tables; rows of only one of them are not counted.

    Returns
    -------
    collections.Counter
        ``(verdict before, verdict after)`` -> number of rows, every pair that occurs
        (equal verdicts included).

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import verdict_changes
    >>> row = {"seed": 0, "r": 2, "n": 2, "m": 1, "method": "global", "kind": "grid",
    ...        "alpha": 0.1, "phi": 1.0}
    >>> dict(verdict_changes([dict(row, verdict="infeasible")],
    ...                      [dict(row, verdict="undecided")]))
    {('infeasible', 'undecided'): 1}
    """
    old = {row_key(row): row["verdict"] for row in before}
    return Counter((old[k], row["verdict"]) for row in after
                   if (k := row_key(row)) in old)


def model_key(row: dict) -> tuple[int, int, int, int]:
    """Which model a row is of: ``(seed, r, n, m)``.

    Parameters
    ----------
    row : dict
        A row of the table (:data:`~tsfuzzy.paper.study.config.COLUMNS`).

    Returns
    -------
    tuple of int

    Examples
    --------
    >>> from tsfuzzy.paper.study import model_key
    >>> model_key({"seed": 3, "r": 2, "n": 2, "m": 1, "method": "global"})
    (3, 2, 2, 1)
    """
    return row["seed"], row["r"], row["n"], row["m"]


def row_key(row: dict) -> tuple:
    """What a row is about: ``(seed, r, n, m, method, kind, alpha, phi)``.

    ``alpha`` and ``phi`` are None where the row has none (the quadratic PDC), and
    ``phi`` is None for a search (its ``phi`` is the search's result, not its input), so
    that rows of two runs of the same model compare by key.

    Parameters
    ----------
    row : dict
        A row of the study table.

    Returns
    -------
    tuple

    Examples
    --------
    >>> import math
    >>> from tsfuzzy.paper.study import row_key
    >>> row_key({"seed": 3, "r": 2, "n": 2, "m": 1, "method": "global",
    ...          "kind": "phi_max", "alpha": 0.1, "phi": 4.2})
    (3, 2, 2, 1, 'global', 'phi_max', 0.1, None)
    >>> row_key({"seed": 3, "r": 2, "n": 2, "m": 1, "method": "quadratic",
    ...          "kind": "grid", "alpha": math.nan, "phi": math.nan})[6:]
    (None, None)
    """
    alpha = None if math.isnan(row["alpha"]) else row["alpha"]
    phi = None if row["kind"] != "grid" or math.isnan(row["phi"]) else row["phi"]
    return model_key(row) + (row["method"], row["kind"], alpha, phi)
