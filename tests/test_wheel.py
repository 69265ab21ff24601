"""The wheel built from the repository installs and works outside it.

The wheel is built from a copy of the package sources (``pip wheel --no-deps
--no-build-isolation``, setuptools from the test's own environment), installed with
``--no-deps`` into a new virtual environment, and run there in isolated mode (``-I``: no
``PYTHONPATH``, no current directory on the path) from a temporary directory. The
dependencies are borrowed from the environment running the tests through a path file
appended *after* the new environment's own site-packages: path files in a directory
listed that way are not processed, so an editable install of ``tsfuzzy`` there is not
seen, and the test asserts that ``tsfuzzy`` is imported from the new environment.

The installed package runs a design and a ``certify_lmis``, and the wheel's metadata
must name only the library's packages as core dependencies: no book stack (Jupyter,
Sphinx, nbval, pytest) and Dask only behind an extra.
"""

from __future__ import annotations

import email
import json
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: the core dependencies a wheel may declare (the library's packages, nothing of the book)
CORE = {"numpy", "scipy", "cvxpy", "clarabel", "matplotlib", "python-flint"}
#: packages allowed only behind an extra
OPTIONAL = {"dask", "distributed", "cryptography", "sympy"}

SCRIPT = r"""
import json, sys
import numpy as np
import cvxpy as cp
import tsfuzzy as tsf
from tsfuzzy.paper import examples

model = examples.stabilization_example(0.0, 1.0)
design = tsf.design_quadratic(model)
A = np.array([[0.0, 1.0], [-2.0, -3.0]])
P = cp.Variable((2, 2), symmetric=True)
lyap = tsf.certify_lmis([A.T @ P + P @ A, -P])
print(json.dumps({"file": tsf.__file__, "version": tsf.__version__,
                  "design": design.verdict, "lyapunov": lyap.verdict,
                  "K": np.asarray(design.K).shape}))
"""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    src.mkdir()
    # the sources only: no build/ or egg-info left over from another build
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    shutil.copytree(ROOT / "tsfuzzy", src / "tsfuzzy",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    out = work / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "--no-index", "-q", "-w", str(out), str(src)],
                   check=True, capture_output=True, text=True)
    (built,) = out.glob("tsfuzzy-*.whl")
    return built


def test_wheel_holds_every_subpackage(wheel):
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    packages = {p.parent.relative_to(ROOT).as_posix()
                for p in (ROOT / "tsfuzzy").rglob("__init__.py")}
    assert {"tsfuzzy", "tsfuzzy/_solve", "tsfuzzy/paper"} <= packages
    for package in packages:
        assert f"{package}/__init__.py" in names, package
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "tsfuzzy").rglob("*.py")}
    assert modules <= names, sorted(modules - names)
    assert not any(n.startswith(("tests/", "chapters/", "book/", "benchmarks/", "studies/"))
                   for n in names)


def test_wheel_metadata_core_dependencies(wheel):
    with zipfile.ZipFile(wheel) as zf:
        (meta,) = [n for n in zf.namelist() if n.endswith(".dist-info/METADATA")]
        msg = email.message_from_bytes(zf.read(meta))
    assert msg["Version"] == __import__("tsfuzzy").__version__
    core, extra = set(), set()
    for req in msg.get_all("Requires-Dist") or []:
        name = req.split(";")[0].split("[")[0]
        for sep in "<>=!~ (":
            name = name.split(sep)[0]
        name = name.strip().lower()
        (extra if "extra ==" in req else core).add(name)
    assert core == CORE, core
    assert extra <= OPTIONAL, extra - OPTIONAL
    assert "dask" in extra


@pytest.fixture(scope="module")
def installed(wheel, tmp_path_factory) -> tuple[Path, Path]:
    """A new environment with the wheel installed: (its python, its directory)."""
    env_dir = tmp_path_factory.mktemp("env") / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env_dir)], check=True)
    python = env_dir / ("Scripts/python.exe" if sys.platform == "win32" else "bin/python")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q",
                    "--no-deps", "--no-index", str(wheel)],
                   check=True, capture_output=True, text=True)
    purelib = subprocess.run([str(python), "-I", "-c",
                              "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                             check=True, capture_output=True, text=True).stdout.strip()
    # the dependencies from this environment, after the new one's own site-packages
    borrowed = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"],
                *site.getsitepackages()}
    (Path(purelib) / "zz_borrowed.pth").write_text(
        "\n".join(sorted(borrowed)) + "\n", encoding="utf-8")
    return python, env_dir


def _run(installed, code: str, cwd: Path) -> str:
    python, _ = installed
    run = subprocess.run([str(python), "-I", "-c", code], check=False, cwd=cwd,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    return run.stdout


def test_wheel_installs_and_runs_outside_the_repository(installed, tmp_path):
    _, env_dir = installed
    got = json.loads(_run(installed, SCRIPT, tmp_path).strip().splitlines()[-1])
    assert Path(got["file"]).resolve().is_relative_to(env_dir.resolve()), got["file"]
    assert not Path(got["file"]).resolve().is_relative_to(ROOT), got["file"]
    assert got["version"] == __import__("tsfuzzy").__version__
    # verdicts, each a certified fact (re-evaluated blocks), not a solver status
    assert got["design"] == "feasible"
    assert got["lyapunov"] == "feasible"
    assert got["K"] == [2, 1, 2]  # r x m x n


def test_readme_example_runs_from_the_wheel(installed, tmp_path):
    """The README's "Use tsfuzzy in your own project" example, run as printed."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Use `tsfuzzy` in your own project"):]
    code = section[section.index("```python\n") + 10:section.index("\n```\n")]
    assert len(code.splitlines()) <= 16
    out = _run(installed, code, tmp_path).split()
    # what its comment says it prints: the verdict, the plant's run, |hdot| to 2 digits
    assert out[:2] == ["feasible", "True"], out
    printed = np.array([float(v.strip("[]")) for v in out[2:] if v.strip("[]")])
    assert np.allclose(printed, 0.34, atol=0.01), printed
