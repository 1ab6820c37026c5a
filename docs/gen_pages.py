"""Pages generated at build time (mkdocs-gen-files), so the site follows the code and results.

* ``reference/``: one API page per public module of ``easdst``, ``formulation``,
  ``heuristics`` and ``navigation`` (found by walking the packages: a new module appears
  without an edit here; modules and packages whose name starts with ``_`` are private and
  skipped, and so is the CLI, which has its own page).
* ``solvers/index.md``: the solver index, from the registry :data:`easdst.solvers.SOLVERS`.
  Each name needs a hand-written page ``docs/solvers/NAME.md``; a registry name without one
  is a warning, so ``mkdocs build --strict`` fails.
* ``solvers/NAME.md``: each hand-written solver page gets a "Parameters" section appended, the
  table of its params model (:data:`easdst.solvers.PARAMS`, :func:`easdst.params.param_rows`),
  so the keys, types, defaults and ranges in the docs are the ones the code checks.
* ``cli.md``: ``easdst COMMAND --help`` of every command, from the typer app.
* ``results/``: ``results/README.md`` and every Markdown file of each ``results/NAME/``
  folder, with the files they link to (figures, tables) copied beside them. A link to a file
  of the repository outside ``results/`` becomes its path in code font; a link to nothing is
  left as it is, so the strict build reports it.
* ``benchmark/configs.md``: ``bench/README.md``, with the same link rule.
"""

from __future__ import annotations

import logging
import re
import sys
from collections.abc import Iterator
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PACKAGES = ("easdst", "formulation", "heuristics", "navigation")
SKIP = ("easdst.cli", "easdst.__main__")
LOG = logging.getLogger("mkdocs.plugins.easdst_pages")
LINK = re.compile(r"(!?)\[([^\]]*)\]\(([^)\s]+)\)")

if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


# --------------------------------------------------------------------------- API reference
def api_modules() -> dict[str, bool]:
    """Dotted names of the public modules of the four packages (sorted), each with whether it
    is a package."""
    names = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts.pop()
            name = ".".join(parts)
            if any(p.startswith("_") for p in parts) or any(
                name == s or name.startswith(s + ".") for s in SKIP
            ):
                continue
            names[name] = is_package
    return dict(sorted(names.items()))


def write_reference(gen) -> None:
    nav = gen.Nav()
    for name, is_package in api_modules().items():
        parts = tuple(name.split("."))
        page = (
            Path("reference", *parts, "index.md")
            if is_package
            else Path("reference", *parts).with_suffix(".md")
        )
        nav[parts] = page.relative_to("reference").as_posix()
        with gen.open(page, "w") as fh:
            fh.write(f"# `{name}`\n\n::: {name}\n")
    with gen.open("reference/SUMMARY.md", "w") as fh:
        fh.writelines(nav.build_literate_nav())


# --------------------------------------------------------------------------- solvers
def solver_pages() -> list[str]:
    """Names of the hand-written solver pages (``docs/solvers/NAME.md``)."""
    return sorted(p.stem for p in (DOCS / "solvers").glob("*.md") if p.stem != "index")


def _summary(name: str) -> str:
    """The first sentence of a solver page (its line after the title)."""
    lines = (DOCS / "solvers" / f"{name}.md").read_text(encoding="utf-8").splitlines()
    body = [ln for ln in lines[1:] if ln.strip()]
    return body[0].strip() if body else ""


def solver_index(registry: dict[str, str], pages: list[str]) -> str:
    """The solver index: every registry name with its entry point and page."""
    rows = ["| `--solver` | entry point | what it is |", "|---|---|---|"]
    for name, target in registry.items():
        if name not in pages:
            LOG.warning(
                "solver %r is in easdst.solvers.SOLVERS but has no docs/solvers/%s.md", name, name
            )
        rows.append(
            f"| [`{name}`]({name}.md) | `{target}` | {_summary(name) if name in pages else ''} |"
        )
    text = [
        "# Solvers",
        "",
        "Every name below is a value of `easdst solve --solver` (and of `solver = ...` in a",
        "benchmark config). The table is generated from the registry `easdst.solvers.SOLVERS`",
        "when the site is built. Every solver returns the same `Result`, and",
        "`easdst.solvers.solve` passes every schedule through `easdst.verify.verify`.",
        "",
        *rows,
    ]
    pending = [p for p in pages if p not in registry]
    if pending:
        text += [
            "",
            "Documented here, not yet in this build's registry (being added): "
            + ", ".join(f"[`{p}`]({p}.md)" for p in pending)
            + ".",
        ]
    return "\n".join(text) + "\n"


def params_section(name: str) -> str:
    """The "Parameters" section of solver ``name``'s page, generated from its params model."""
    from easdst.params import markdown_table, param_rows
    from easdst.solvers import PARAMS, params_model

    model = params_model(name)
    module, cls = PARAMS[name].split(":")
    page = "../reference/" + module.replace(".", "/") + ".md"
    rows = param_rows(model, passthrough=False)
    text = [
        "",
        "## Parameters",
        "",
        "`--param KEY=VALUE` (and `params = { ... }` in a benchmark config), generated from",
        f"[`{module}.{cls}`]({page}) when the site is built. `easdst params {name}` prints the",
        "same table (with every pass-through field); a key it does not list is refused.",
        "",
    ]
    if rows:
        text += [markdown_table(rows), ""]
    if model.passthrough:
        text += [model.passthrough, ""]
    return "\n".join(text)


def write_solvers(gen) -> None:
    from easdst.solvers import SOLVERS

    pages = solver_pages()
    with gen.open("solvers/index.md", "w") as fh:
        fh.write(solver_index(SOLVERS, pages))
    for name in SOLVERS:
        if name in pages:
            with gen.open(f"solvers/{name}.md", "a") as fh:
                fh.write(params_section(name))
    order = [*SOLVERS, *(p for p in pages if p not in SOLVERS)]
    with gen.open("solvers/SUMMARY.md", "w") as fh:
        fh.write("* [Index](index.md)\n")
        fh.writelines(f"* [{name}]({name}.md)\n" for name in order if name in pages)


# --------------------------------------------------------------------------- CLI
def _commands(group, prefix: tuple[str, ...] = ()) -> Iterator[tuple[str, ...]]:
    for name in sorted(getattr(group, "commands", {})):
        sub = group.commands[name]
        yield (*prefix, name)
        if getattr(sub, "commands", None):
            yield from _commands(sub, (*prefix, name))


def write_cli(gen) -> None:
    import typer
    from typer.testing import CliRunner

    from easdst.cli import app

    runner = CliRunner()
    env = {"COLUMNS": "100", "NO_COLOR": "1", "TERM": "dumb"}
    text = [
        "# Command line",
        "",
        "`easdst COMMAND --help` for every command, generated from the typer app when the site",
        "is built. Errors a user can cause end with one line and exit status 2.",
    ]
    for path in _commands(typer.main.get_command(app)):
        out = runner.invoke(app, [*path, "--help"], env=env, prog_name="easdst").output
        text += ["", f"## `easdst {' '.join(path)}`", "", "```text", out.strip("\n"), "```"]
    with gen.open("cli.md", "w") as fh:
        fh.write("\n".join(text) + "\n")


# --------------------------------------------------------------------------- copied pages
def _page_name(path: Path) -> str:
    return "index.md" if path.name == "README.md" else path.name


def copy_markdown(gen, source: Path, dest: Path, tree: Path, site_tree: Path) -> None:
    """Copy ``source`` to the site page ``dest``, with the files it links to inside ``tree``.

    Parameters
    ----------
    gen
        The mkdocs_gen_files module.
    source
        A Markdown file of the repository.
    dest
        Its page in the site (relative to the docs folder).
    tree
        The repository folder whose files the page may link to.
    site_tree
        Where ``tree`` is mirrored in the site (linked files are copied there, so relative
        links keep working).
    """
    text = source.read_text(encoding="utf-8")

    def fix(match: re.Match[str]) -> str:
        bang, label, target = match.groups()
        if re.match(r"^[a-z]+:|^#|^/", target):
            return match.group(0)
        file_part, _, anchor = target.partition("#")
        linked = (source.parent / file_part).resolve()
        if not linked.exists():
            return match.group(0)  # broken: the strict build says so
        inside = linked.is_file() and linked.is_relative_to(tree)
        if inside and linked.suffix == ".md":
            new = Path(file_part).with_name(_page_name(linked)).as_posix()
            return f"{bang}[{label}]({new}{'#' + anchor if anchor else ''})"
        if inside:
            rel = linked.relative_to(tree)
            with gen.open((site_tree / rel).as_posix(), "wb") as fh:
                fh.write(linked.read_bytes())
            return match.group(0)
        shown = linked.relative_to(ROOT).as_posix() if linked.is_relative_to(ROOT) else target
        return f"{label} (`{shown}`)"

    with gen.open(dest.as_posix(), "w") as fh:
        fh.write(LINK.sub(fix, text))


def write_results(gen) -> None:
    results = ROOT / "results"
    nav = ["* [Overview](index.md)\n"]
    if (results / "README.md").exists():
        copy_markdown(
            gen, results / "README.md", Path("results/index.md"), results, Path("results")
        )
    for folder in sorted(p for p in results.iterdir() if p.is_dir()):
        pages = sorted(folder.glob("*.md"), key=lambda p: (p.name != "README.md", p.name))
        if not pages:
            continue
        nav.append(f"* {folder.name}\n")
        for md in pages:
            dest = Path("results", folder.name, _page_name(md))
            copy_markdown(gen, md, dest, results, Path("results"))
            title = "README" if md.name == "README.md" else md.stem
            nav.append(f"    * [{title}]({folder.name}/{_page_name(md)})\n")
    with gen.open("results/SUMMARY.md", "w") as fh:
        fh.writelines(nav)


def write_bench_configs(gen) -> None:
    source = ROOT / "bench" / "README.md"
    if source.exists():
        copy_markdown(gen, source, Path("benchmark/configs.md"), ROOT / "bench", Path("benchmark"))


def main() -> None:
    import mkdocs_gen_files as gen

    write_reference(gen)
    write_solvers(gen)
    write_cli(gen)
    write_results(gen)
    write_bench_configs(gen)


if __name__ in ("__main__", "<run_path>"):
    main()
