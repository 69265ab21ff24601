"""CITATION.cff is valid Citation File Format 1.2.0 and agrees with the rest of the repo.

Checked: the fields the format requires (``cff-version``, ``message``, ``title``,
``authors``), the types of those used here, and that the preferred citation (the paper)
has the title and authors of ``book/references.bib`` and of the README's "How to cite".
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
PAPER_KEY = "mozelli2024newcontrol"
# the reference types of the format (schema 1.2.0, definitions.reference.type)
REFERENCE_TYPES = {
    "art", "article", "audiovisual", "bill", "blog", "book", "catalogue", "conference",
    "conference-paper", "data", "database", "dictionary", "edited-work", "encyclopedia",
    "film-broadcast", "generic", "government-document", "grant", "hearing",
    "historical-work", "legal-case", "legal-rule", "magazine-article", "manual", "map",
    "multimedia", "music", "newspaper-article", "pamphlet", "patent", "personal-communication",
    "proceedings", "report", "serial", "slides", "software", "software-code",
    "software-container", "software-executable", "software-virtual-machine",
    "sound-recording", "standard", "statute", "thesis", "unpublished", "video",
    "website"}


def _cff() -> dict:
    return yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))


def _check_authors(authors) -> None:
    assert isinstance(authors, list) and authors, "authors: a non-empty list"
    for person in authors:
        assert isinstance(person, dict), person
        # a person (family-names, given-names) or an entity (name)
        assert "name" in person or {"family-names", "given-names"} <= person.keys(), person
        assert all(isinstance(v, str) and v for v in person.values()), person


def _bib_entry(key: str) -> dict:
    text = (ROOT / "book" / "references.bib").read_text(encoding="utf-8")
    body = text[text.index("{" + key + ","):]
    body = body[:body.index("\n}")]
    fields = dict(re.findall(r"^\s*(\w+)\s*=\s*\{(.*)\},?\s*$", body, re.MULTILINE))
    return {k: re.sub(r"[{}]", "", v) for k, v in fields.items()}


def _normal(text: str) -> str:
    return " ".join(text.split())


def test_required_fields_and_types():
    cff = _cff()
    assert cff["cff-version"] == "1.2.0"
    for key in ("message", "title"):
        assert isinstance(cff[key], str) and cff[key].strip(), key
    _check_authors(cff["authors"])
    assert cff.get("type", "software") in ("software", "dataset")


def test_version_is_the_package_version():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert str(_cff()["version"]) == project["version"]


def test_preferred_citation_is_the_paper():
    ref = _cff()["preferred-citation"]
    assert ref["type"] in REFERENCE_TYPES
    _check_authors(ref["authors"])
    bib = _bib_entry(PAPER_KEY)
    assert _normal(ref["title"]) == _normal(bib["title"])
    names = [f"{a['family-names']}, {a['given-names']}" for a in ref["authors"]]
    assert names == [_normal(a) for a in bib["author"].split(" and ")]
    # a @misc entry in references.bib is a "generic" reference
    assert ref["type"] == "generic"
    assert ref.get("notes") == bib.get("note")


def test_the_readme_cites_the_same():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## How to cite"):]
    assert "CITATION.cff" in section
    cff = _cff()
    ref = cff["preferred-citation"]
    flat = _normal(re.sub(r"[{}]", "", section))
    assert _normal(ref["title"]) in flat
    for a in ref["authors"]:
        assert f"{a['family-names']}, {a['given-names']}" in flat
    assert "@misc{" + PAPER_KEY in section
    assert _normal(cff["title"]) in flat
    assert f"version = {cff['version']}" in flat
