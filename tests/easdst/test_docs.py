"""The ecosystem around the package: JupyterLab in the venv, and the documentation site's sources.

``make test`` builds the site itself (``mkdocs build --strict``); these tests check what the
build cannot: that the solver pages cover every ``--solver`` name ``easdst solve --help`` lists
and every registry name, that the generated API reference finds new modules, and that the
results pages keep their figures and report broken links.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from easdst.solvers import SOLVERS
from tests.paths import ROOT

BIN = Path(sys.executable).parent


def _gen_pages():
    spec = importlib.util.spec_from_file_location("gen_pages", ROOT / "docs" / "gen_pages.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def solver_names_in_help() -> list[str]:
    """The names the ``--solver`` option of ``easdst solve --help`` lists."""
    env = {**os.environ, "COLUMNS": "250", "NO_COLOR": "1", "TERM": "dumb"}
    out = subprocess.run(
        [sys.executable, "-m", "easdst.cli", "solve", "--help"],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        check=True,
    ).stdout
    row = next(line for line in out.splitlines() if "--solver" in line)
    text = row.split("--solver", 1)[1]
    text = re.sub(r"<[^>]*>|\[(required|default:[^\]]*)\]|[│|]", " ", text)
    text = re.sub(r"\b[A-Z]+\b", " ", text)  # metavars such as TEXT
    names = [re.match(r"\s*([a-z][a-z0-9_]*)", part) for part in text.split(",")]
    return [m.group(1) for m in names if m]


def test_jupyter_lab_version_runs_in_the_venv():
    out = subprocess.run(
        [str(BIN / "jupyter"), "lab", "--version"], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    assert re.fullmatch(r"4\.\d+\.\d+\S*", out.stdout.strip())


def test_every_solver_that_solve_help_lists_has_a_docs_page():
    names = solver_names_in_help()
    assert {"cpsat", "milp", "greedy", "apso"} <= set(names)  # the parser reads the row
    pages = set(_gen_pages().solver_pages())
    assert set(names) <= pages, f"no docs/solvers/NAME.md for {sorted(set(names) - pages)}"


def test_every_registry_solver_has_a_page_in_the_generated_index():
    gen = _gen_pages()
    index = gen.solver_index(SOLVERS, gen.solver_pages())
    for name in SOLVERS:
        assert f"[`{name}`]({name}.md)" in index
    assert {"ig", "lbbd"} <= set(gen.solver_pages())  # written ahead of their registration


def test_a_registry_solver_without_a_page_is_a_build_warning(caplog):
    gen = _gen_pages()
    with caplog.at_level(logging.WARNING, logger="mkdocs"):
        gen.solver_index({**SOLVERS, "nosuch": "x:solve"}, gen.solver_pages())
    assert any("nosuch" in r.getMessage() for r in caplog.records)


def test_api_reference_is_generated_from_the_packages():
    modules = _gen_pages().api_modules()
    for name in ("easdst.compiled", "easdst.export.rosbag", "formulation.cpsat", "heuristics.ga"):
        assert name in modules
    assert modules["easdst.decoder"] is True and modules["easdst.verify"] is False
    assert not [m for m in modules if m.startswith("easdst.cli") or "._" in m]


class _FakeGen:
    """Stands in for mkdocs_gen_files: writes the virtual files under a folder."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def open(self, name, mode="r"):
        path = self.root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        return open(path, mode, encoding=None if "b" in mode else "utf-8")


def test_copied_results_pages_keep_their_figures_and_leave_broken_links_broken(tmp_path):
    gen = _gen_pages()
    tree = tmp_path / "repo" / "results"
    (tree / "run" / "figures").mkdir(parents=True)
    (tree / "run" / "figures" / "a.png").write_bytes(b"png")
    (tmp_path / "repo" / "bench.toml").write_text("x = 1")
    (tree / "run" / "README.md").write_text(
        "![a](figures/a.png) [cfg](../../bench.toml) [gone](figures/missing.png) [r](report.md)"
    )
    (tree / "run" / "report.md").write_text("# r")
    site = tmp_path / "site"
    gen.copy_markdown(
        _FakeGen(site),
        tree / "run" / "README.md",
        Path("results/run/index.md"),
        tree,
        Path("results"),
    )
    page = (site / "results" / "run" / "index.md").read_text()
    assert (site / "results" / "run" / "figures" / "a.png").read_bytes() == b"png"
    assert "![a](figures/a.png)" in page and "[gone](figures/missing.png)" in page
    assert "[cfg]" not in page and "`" in page  # outside the tree: a path in code font
    assert "[r](report.md)" in page


@pytest.mark.parametrize("page", ["problem.md", "getting-started.md", "export.md"])
def test_hand_written_pages_exist(page):
    assert (ROOT / "docs" / page).read_text(encoding="utf-8").startswith("# ")
