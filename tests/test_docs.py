"""Every ```python block of README.md and of docs/**/*.md runs as written; the docs site builds.

The blocks of one file run in order in one namespace, in a temporary directory holding a copy
of ``examples/data`` (so the paths the docs use, e.g. ``examples/data/sample_motion_log.csv``,
are those of a checkout), with matplotlib's Agg backend. ``mkdocs build --strict`` fails on any
warning (a broken link, a docstring griffe cannot parse); it is skipped only when mkdocs is
missing *and* ``NIASA_SKIP_DOCS_BUILD=1`` says that is intended.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```\s*$", re.MULTILINE | re.DOTALL)


def python_blocks(path: Path) -> list[str]:
    """The ```python blocks of a Markdown file, in order."""
    return BLOCK.findall(path.read_text(encoding="utf-8"))


def _pages_with_code() -> list[Path]:
    return [p for p in PAGES if python_blocks(p)]


@pytest.fixture
def in_checkout_copy(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    shutil.copytree(ROOT / "examples" / "data", tmp_path / "examples" / "data")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


def test_the_readme_and_docs_have_code() -> None:
    assert ROOT / "README.md" in _pages_with_code()
    assert len(_pages_with_code()) >= 5


@pytest.mark.parametrize("page", _pages_with_code(), ids=lambda p: str(p.relative_to(ROOT)))
def test_code_blocks_run_as_written(page: Path, in_checkout_copy: Path) -> None:
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    namespace: dict[str, object] = {"__name__": "__docs__"}
    try:
        for k, code in enumerate(python_blocks(page)):
            compiled = compile(code, f"{page.name}[block {k}]", "exec")
            with warnings.catch_warnings():
                # Code a user copies must not warn either; but matplotlib's Agg backend says
                # "cannot show" if a block calls plt.show(), which is fine here.
                warnings.filterwarnings("ignore", message=".*non-interactive.*")
                exec(compiled, namespace)
    finally:
        plt.close("all")


def test_docs_site_builds_strict(tmp_path: Path) -> None:
    if importlib.util.find_spec("mkdocs") is None:
        if os.environ.get("NIASA_SKIP_DOCS_BUILD") == "1":
            pytest.skip("mkdocs is not installed and NIASA_SKIP_DOCS_BUILD=1")
        pytest.fail("mkdocs is missing: pip install '.[docs]' (or set NIASA_SKIP_DOCS_BUILD=1)")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert (tmp_path / "reference" / "stage" / "index.html").is_file()
