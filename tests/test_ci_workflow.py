"""The GitHub Actions workflow runs exactly what CI runs everywhere: ``.ci/run``."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOW = ROOT / ".github" / "workflows" / "ci.yml"


def _workflow() -> dict:
    return yaml.safe_load(WORKFLOW.read_text())


def test_one_job_on_ubuntu_with_python_3_11():
    jobs = _workflow()["jobs"]
    assert len(jobs) == 1, f"one job expected, found {list(jobs)}"
    (job,) = jobs.values()
    assert str(job["runs-on"]).startswith("ubuntu"), job["runs-on"]
    container = job["container"]
    image = container["image"] if isinstance(container, dict) else container
    assert image.startswith("python:3.11"), image


def test_it_checks_out_and_runs_ci_run():
    (job,) = _workflow()["jobs"].values()
    steps = job["steps"]
    assert [s.get("uses", "").split("@")[0] for s in steps[:-1]] == ["actions/checkout"]
    assert steps[-1]["run"].strip() == ".ci/run"


def test_it_runs_on_push_and_pull_request():
    # PyYAML reads the key `on` as the boolean True (YAML 1.1)
    triggers = _workflow().get("on", _workflow().get(True))
    assert "push" in triggers and "pull_request" in triggers, triggers


def test_ci_run_is_executable_and_calls_the_three_targets():
    script = ROOT / ".ci" / "run"
    assert os.access(script, os.X_OK)
    commands = [line.strip() for line in script.read_text().splitlines()
                if line.strip().startswith("make ")]
    assert commands == ["make test", "make book", "make browser-test"], commands
