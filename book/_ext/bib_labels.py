"""The bibliography's labels: pybtex's alpha labels, without a year that is not one.

The paper is an undated preprint (``year = {undated}`` in ``references.bib``): the alpha
label style appends the year's last two characters, which would label it "[MCed]". This
style, registered as the pybtex formatting style ``tsfuzzy_alpha`` (``_config.yml``:
``bibtex_default_style``), is alpha with the year left out of a label when its last two
characters are not digits: "[MC]".
"""

from __future__ import annotations

from pybtex.database import Entry
from pybtex.plugin import register_plugin
from pybtex.style.formatting.alpha import Style as AlphaStyle
from pybtex.style.labels.alpha import LabelStyle as AlphaLabelStyle
from sphinx.application import Sphinx


class LabelStyle(AlphaLabelStyle):
    """Alpha labels; a year whose last two characters are not digits is left out."""

    def format_label(self, entry: Entry) -> str:
        year = entry.fields.get("year", "")
        if year and not year[-2:].isdigit():
            fields = {k: v for k, v in entry.fields.items() if k != "year"}
            entry = Entry(entry.type, fields=fields, persons=entry.persons)
        return super().format_label(entry)


class Style(AlphaStyle):
    """pybtex's alpha style with :class:`LabelStyle`."""

    default_label_style = "tsfuzzy_alpha"


register_plugin("pybtex.style.labels", "tsfuzzy_alpha", LabelStyle)
register_plugin("pybtex.style.formatting", "tsfuzzy_alpha", Style)


def setup(app: Sphinx) -> dict:
    return {"parallel_read_safe": True, "parallel_write_safe": True}
