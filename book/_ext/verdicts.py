"""The verdicts of the reproduction report: badges, a shorter table layout, a summary.

The report (``book/report.md``) keeps its tables in the source as five-column Markdown
tables (claim, computed here, verdict, infeasibility, where), one row per claim, so that
a row reads as one line of text. At build time, once the glued values are pasted in
(myst-nb's cross-document glue is a post-transform of priority 5), this extension:

* renders inline math in pasted text: a value glued as a string is pasted as plain text,
  so a ``$L$`` in it would show its dollars; every ``$...$`` of a pasted string becomes
  math (``PastedMath``, on every page);
* finds the verdicts of every table that has a *Verdict* column (the report's and the
  landing page's): each value glued into a verdict cell that is one of ``VERDICTS``, and
  a verdict typed at the start of the cell, and shows each as a badge
  (``<span class="tsf-badge tsf-badge-reproduced">reproduced</span>``; colours in
  ``book/_static/verdicts.css``, the word always shown, in a ``tsf-badge-word`` span;
  a badge of a pasted verdict has the class ``tsf-badge-pasted``).
  A verdict cell that holds no verdict is a build warning (an error under ``-W``).
  A typed *finding* may say what it found: ``finding: the true regions nearly equal``
  puts the words after the colon (the rest of the cell's first paragraph, math and
  pasted values included) into the badge, after the word, in a ``tsf-badge-gist`` span;
* lays out each five-column table of the report as three columns, *Claim*, *Verdict*
  and *Where*: the claim cell holds the claim, then its evidence (the *Computed here*
  cell) in a collapsible ``<details>`` and the *Infeasibility* cell on a line of its own.
  The text of every cell is kept as it is; only where it is shown changes. The rows are
  numbered through the page (1, 2, ...; the number, shown before the claim, is a link to
  the row, whose id is ``tsf-row-<n>``). Every table then fits its column at a
  1280-pixel window (tests/browser/test_report_layout.py);
* replaces each ``{verdict-summary}`` directive with the number of rows per verdict of
  the report's tables, counted from the pasted values of this build (never typed), and
  after each count the numbers of its rows, each a link to the row. A row with two
  verdicts (one per part of a claim) counts under each.

Directive::

    :::{verdict-summary}
    :::

counts the tables of ``book/report`` (``:doc:`` names another page) and, on a page other
than the counted one, links to it.
"""

from __future__ import annotations

import re
from collections import Counter
from typing import ClassVar

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.application import Sphinx
from sphinx.transforms.post_transforms import SphinxPostTransform
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)

# The report's verdict words (its "How to read it" paragraph) and "finding", in the order
# the summary lists them; the CSS class of each badge is tsf-badge-<slug>.
VERDICTS = {
    "reproduced": "reproduced",
    "reproduced with a difference": "difference",
    "not reproduced": "not-reproduced",
    "refuted": "refuted",
    "not checked": "not-checked",
    "finding": "finding",
}
# a verdict typed at the start of a cell: the longest word first, then a non-letter
_WORDS = "|".join(re.escape(v) for v in sorted(VERDICTS, key=len, reverse=True))
_LEADING = re.compile(rf"({_WORDS})(?![\w-])")
# the header of the report's tables
REPORT_HEADER = ("Claim (paper, section)", "Computed here", "Verdict", "Infeasibility",
                 "Where")
# widths (percent) of the report's columns once laid out: claim, verdict, where (the
# stylesheet sets them, as myst-parser's tables have no <colgroup>)
REPORT_WIDTHS = (58, 26, 16)


# what a finding found, typed after its word: "finding: <a few words>"
GIST_OF = "finding"
# inline math in a pasted string: $...$, no blank just inside the dollars
_PASTED_MATH = re.compile(r"\$(?=\S)([^$\n]*?\S)\$")
# the id of the report's row n, and the first characters of its claim in a link's title
ROW_ID = "tsf-row-{}"
TITLE_CHARS = 90


def badge(verdict: str, gist: list[nodes.Node] | None = None,
          pasted: bool = False) -> nodes.inline:
    """The badge of one verdict word, with what a finding found (``gist``) after it.

    ``pasted``: the word is a value pasted by glue (class ``tsf-badge-pasted``), not typed.
    """
    node = nodes.inline("", "", classes=["tsf-badge", f"tsf-badge-{VERDICTS[verdict]}"])
    if pasted:
        node["classes"].append("tsf-badge-pasted")
    node += nodes.inline(verdict, verdict, classes=["tsf-badge-word"])
    if gist:
        node["classes"].append("tsf-badge-with-gist")
        node += nodes.Text(": ")
        what = nodes.inline("", "", classes=["tsf-badge-gist"])
        what.extend(gist)
        node += what
    return node


def verdict_of(node: nodes.inline) -> str:
    """The verdict word of a badge (without the gist of a finding)."""
    word = next((n for n in node.findall(nodes.inline)
                 if "tsf-badge-word" in n["classes"]), node)
    return word.astext().strip()


def _badges(node: nodes.Node) -> list[nodes.inline]:
    return [n for n in node.findall(nodes.inline) if "tsf-badge" in n["classes"]]


class verdict_summary(nodes.General, nodes.Element):
    """Placeholder of a summary, filled in by :class:`VerdictTables`."""


class evidence(nodes.General, nodes.Element):
    """A collapsible block: ``<details class="tsf-evidence"><summary>...``."""


def _visit_evidence(self, node: evidence) -> None:
    self.body.append('<details class="tsf-evidence"><summary>'
                     f'{self.encode(node["summary"])}</summary>\n'
                     '<div class="tsf-evidence-body">\n')


def _depart_evidence(self, node: evidence) -> None:
    self.body.append("</div></details>\n")


def _visit_passthrough(self, node) -> None:
    pass


def _visit_skip(self, node) -> None:
    raise nodes.SkipNode


class VerdictSummaryDirective(SphinxDirective):
    has_content = False
    option_spec: ClassVar[dict] = {"doc": directives.unchanged}

    def run(self):
        node = verdict_summary()
        node["doc"] = self.options.get("doc", "book/report")
        self.set_source_info(node)
        return [node]


def _header(table: nodes.table) -> list[str]:
    thead = next(iter(table.findall(nodes.thead)), None)
    if thead is None:
        return []
    row = next(iter(thead.findall(nodes.row)), None)
    return [entry.astext().strip() for entry in row.children] if row is not None else []


def _body_rows(table: nodes.table) -> list[nodes.row]:
    return [row for tbody in table.findall(nodes.tbody) for row in tbody.children
            if isinstance(row, nodes.row)]


def badge_cell(entry: nodes.entry) -> list[str]:
    """Turn the verdicts of a verdict cell into badges; the verdicts, in order."""
    # values pasted by glue: an inline of class "pasted-text" holding exactly a verdict
    pasted = [n for n in entry.findall(nodes.inline)
              if "pasted-text" in n["classes"] and n.astext().strip() in VERDICTS]
    # a verdict typed at the start of the cell
    first = next(iter(entry.findall(nodes.Text)), None)
    typed = None
    if first is not None and not any(first.parent is n for n in pasted):
        m = _LEADING.match(first.astext())
        if m:
            typed = m.group(1)
    if typed is not None:
        text = first.astext()
        parent = first.parent
        rest = text[len(typed):]
        index = parent.index(first)
        gist = None
        if typed == GIST_OF and rest.startswith(":"):
            # "finding: <gist>": the rest of the paragraph goes into the badge
            gist = [nodes.Text(rest[1:].lstrip())] if rest[1:].strip() else []
            gist += [child.deepcopy() for child in parent.children[index + 1:]]
            for child in list(parent.children[index + 1:]):
                parent.remove(child)
            rest = ""
        new = [badge(typed, gist)] + ([nodes.Text(rest)] if rest else [])
        parent.remove(first)
        for k, n in enumerate(new):
            parent.insert(index + k, n)
    for n in pasted:
        word = n.astext().strip()
        n.replace_self(badge(word, pasted=True))
    # in the order they are shown
    return [verdict_of(n) for n in _badges(entry)]


def _paragraphs(entry: nodes.entry) -> list[nodes.Node]:
    """The content of a table cell, as body elements."""
    return [child.deepcopy() for child in entry.children]


def _labelled(label: str, entry: nodes.entry, classes: list[str]) -> nodes.paragraph:
    """A paragraph "Label: <the cell's inline content>"."""
    para = nodes.paragraph(classes=classes)
    para += nodes.strong(label, label)
    para += nodes.Text(" ")
    for child in entry.children:
        if isinstance(child, nodes.paragraph):
            para.extend(c.deepcopy() for c in child.children)
        else:  # not expected in a Markdown table cell
            para += nodes.Text(child.astext())
    return para


def _entry(children: list[nodes.Node], classes: list[str]) -> nodes.entry:
    entry = nodes.entry(classes=classes)
    entry.extend(children)
    return entry


def _row_number(number: int) -> nodes.reference:
    """The number shown before a row's claim: a link to the row itself."""
    ref = nodes.reference("", "", internal=True, refuri=f"#{ROW_ID.format(number)}",
                          classes=["tsf-row-number"])
    ref["reftitle"] = f"row {number}"
    ref += nodes.Text(str(number))
    return ref


def relayout(table: nodes.table, first: int = 1) -> nodes.table:
    """The report's five-column table as three columns (claim, verdict, where).

    Its rows are numbered from ``first`` on (the count goes on through the page).
    """
    # the column widths are set by book/_static/verdicts.css (REPORT_WIDTHS)
    new = nodes.table(classes=[*table["classes"], "tsf-report-table"])
    for attr in ("ids", "names"):
        new[attr] = list(table[attr])
    new.source, new.line = table.source, table.line
    tgroup = nodes.tgroup(cols=3)
    new += tgroup
    for width in REPORT_WIDTHS:
        tgroup += nodes.colspec(colwidth=width)
    thead = nodes.thead()
    tgroup += thead
    head = nodes.row()
    for title in ("Claim (paper, section)", "Verdict", "Where"):
        head += _entry([nodes.paragraph(title, title)], [])
    thead += head
    tbody = nodes.tbody()
    tgroup += tbody
    for number, row in enumerate(_body_rows(table), start=first):
        claim, computed, verdict, infeasibility, where = row.children
        details = evidence(summary="Computed here")
        details.extend(_paragraphs(computed))
        claim_cell = _paragraphs(claim)
        lead = next((p for p in claim_cell if isinstance(p, nodes.paragraph)), None)
        if lead is None:
            lead = nodes.paragraph()
            claim_cell.insert(0, lead)
        lead.insert(0, nodes.Text(" "))
        lead.insert(0, _row_number(number))
        claim_cell += [
            details, _labelled("Infeasibility:", infeasibility, ["tsf-infeasibility"])]
        new_row = nodes.row(classes=["tsf-claim"], ids=[ROW_ID.format(number)])
        new_row["number"] = number
        new_row["claim"] = " ".join(claim.astext().split())[:TITLE_CHARS]
        new_row += _entry(claim_cell, ["tsf-claim-cell"])
        new_row += _entry(_paragraphs(verdict), ["tsf-verdict-cell"])
        new_row += _entry(_paragraphs(where), ["tsf-where-cell"])
        tbody += new_row
    return new


def report_rows(document: nodes.document) -> list[tuple[int, str, list[str]]]:
    """Each row of the report tables of a resolved, laid-out page: its number, the start
    of its claim and its verdicts."""
    rows = []
    for row in document.findall(nodes.row):
        if "tsf-claim" not in row["classes"]:
            continue
        if not any("tsf-report-table" in t["classes"] for t in _tables_of(row)):
            continue
        cell = next(c for c in row.children if "tsf-verdict-cell" in c["classes"])
        rows.append((row["number"], row["claim"], [verdict_of(n) for n in _badges(cell)]))
    return rows


def _tables_of(node: nodes.Node):
    while node is not None:
        if isinstance(node, nodes.table):
            yield node
        node = node.parent


def _row_link(number: int, claim: str, page: str) -> nodes.reference:
    ref = nodes.reference("", "", internal=True, refuri=f"{page}#{ROW_ID.format(number)}",
                          classes=["tsf-row-link"])
    ref["reftitle"] = f"row {number}: {claim}"
    ref += nodes.Text(str(number))
    return ref


def summary_nodes(rows: list[tuple[int, str, list[str]]], link: nodes.Node | None,
                  page: str = "") -> nodes.container:
    """The summary block: per verdict, its badge, its count and links to its rows.

    ``page`` is the relative address of the counted page ("" on that page itself).
    """
    counts = Counter(v for _, _, verdicts in rows for v in dict.fromkeys(verdicts))
    double = sum(1 for _, _, verdicts in rows if len(set(verdicts)) > 1)
    box = nodes.container(classes=["tsf-verdict-summary"])
    intro = nodes.paragraph(classes=["tsf-summary-title"])
    intro += nodes.Text(f"{len(rows)} rows of the ")
    intro += link if link is not None else nodes.Text("tables below")
    intro += nodes.Text(", by verdict (counted when the book is built), with the "
                        "numbers of the rows:")
    box += intro
    items = nodes.bullet_list(classes=["tsf-summary-list"])
    for verdict in VERDICTS:
        item = nodes.list_item(classes=["tsf-summary-item"])
        para = nodes.paragraph()
        para += badge(verdict)
        para += nodes.Text(" ")
        para += nodes.inline(str(counts[verdict]), str(counts[verdict]),
                             classes=["tsf-count"])
        which = nodes.inline("", "", classes=["tsf-summary-rows"])
        numbered = [(n, claim) for n, claim, verdicts in rows if verdict in verdicts]
        which += nodes.Text("rows " if len(numbered) > 1 else "row " if numbered else "")
        for k, (number, claim) in enumerate(numbered):
            if k:
                which += nodes.Text(", ")
            which += _row_link(number, claim, page)
        para += nodes.Text(" ")
        para += which
        item += para
        items += item
    box += items
    if double:
        note = (f"{double} row{'s' if double > 1 else ''} give{'' if double > 1 else 's'} "
                "two verdicts, one per part of the claim, and "
                f"{'are' if double > 1 else 'is'} counted under each.")
        box += nodes.paragraph(note, note, classes=["tsf-summary-note"])
    return box


class PastedMath(SphinxPostTransform):
    """Inline math (``$...$``) in values pasted by glue, rendered as math."""

    default_priority = 800  # after myst-nb's ReplacePendingGlueReferences (5)

    def run(self, **kwargs) -> None:
        for pasted in list(self.document.findall(nodes.inline)):
            if "pasted-text" not in pasted["classes"]:
                continue
            for text in list(pasted.findall(nodes.Text)):
                value = text.astext()
                parts = _PASTED_MATH.split(value)
                if len(parts) == 1:
                    continue
                new: list[nodes.Node] = []
                for k, part in enumerate(parts):
                    if k % 2:
                        new.append(nodes.math(f"${part}$", part))
                    elif part:
                        new.append(nodes.Text(part))
                parent = text.parent
                index = parent.index(text)
                parent.remove(text)
                for j, n in enumerate(new):
                    parent.insert(index + j, n)


class VerdictTables(SphinxPostTransform):
    """Badges, the report's layout and the summaries, once the glued values are in."""

    default_priority = 900  # after myst-nb's ReplacePendingGlueReferences (5)

    def run(self, **kwargs) -> None:
        docname = self.env.docname
        number = 1  # the report's rows are numbered through the page
        for table in list(self.document.findall(nodes.table)):
            header = _header(table)
            if "Verdict" not in header:
                continue
            column = header.index("Verdict")
            for row in _body_rows(table):
                cell = row.children[column]
                if not badge_cell(cell):
                    logger.warning(f"verdict cell without a verdict ({', '.join(VERDICTS)}):"
                                   f" {cell.astext()[:80]!r}", location=row,
                                   type="verdicts", subtype="missing")
                cell["classes"].append("tsf-verdict-cell")
            if tuple(header) == REPORT_HEADER:
                table.replace_self(relayout(table, number))
                number += len(_body_rows(table))
            elif "tsf-verdict-table" not in table["classes"]:
                table["classes"].append("tsf-verdict-table")
        for node in list(self.document.findall(verdict_summary)):
            doc = node["doc"]
            page = ""
            if doc == docname:
                rows, link = report_rows(self.document), None
            else:
                if doc not in self.env.all_docs:
                    logger.warning(f"verdict-summary: no page {doc!r}", location=node)
                    node.parent.remove(node)
                    continue
                other = self.env.get_and_resolve_doctree(doc, self.app.builder)
                rows = report_rows(other)
                page = self.app.builder.get_relative_uri(docname, doc)
                link = nodes.reference("", "", internal=True, refuri=page)
                link += nodes.Text(self.env.titles[doc].astext())
            if not rows:
                logger.warning(f"verdict-summary: no report table in {doc!r}", location=node)
            node.replace_self(summary_nodes(rows, link, page))


def setup(app: Sphinx) -> dict:
    app.add_node(verdict_summary, html=(_visit_skip, None), latex=(_visit_skip, None),
                 text=(_visit_skip, None))
    app.add_node(evidence, html=(_visit_evidence, _depart_evidence),
                 latex=(_visit_passthrough, _visit_passthrough),
                 text=(_visit_passthrough, _visit_passthrough))
    app.add_directive("verdict-summary", VerdictSummaryDirective)
    app.add_post_transform(PastedMath)
    app.add_post_transform(VerdictTables)
    app.add_css_file("verdicts.css")
    return {"parallel_read_safe": True, "parallel_write_safe": True}
