"""Every committed benchmark table regenerates byte for byte from its committed store."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from easdst.bench.report import write_report
from tests import paths

# committed stores are the ones with committed tables (results/demo/ is a local, ignored run)
STORES = sorted(
    p for p in paths.ROOT.glob("results/*/results.sqlite") if (p.parent / "tables").is_dir()
)


@pytest.mark.slow
@pytest.mark.parametrize("store", STORES, ids=lambda p: p.parent.name)
def test_committed_tables_regenerate_byte_for_byte_from_the_committed_store(tmp_path, store):
    copy = tmp_path / "results.sqlite"
    shutil.copy(store, copy)  # the report never writes into the committed store
    out = tmp_path / "report"
    write_report(copy, out, figures_too=False)
    committed = store.parent / "tables"
    names = sorted(p.name for p in committed.iterdir())
    assert names == sorted(p.name for p in (out / "tables").iterdir())
    for name in names:
        assert (out / "tables" / name).read_bytes() == (committed / name).read_bytes(), name


def test_there_are_committed_stores_to_check() -> None:
    assert {p.parent.name for p in STORES} >= {"paper-scenario-a", "paper-scenario-b"}
    assert all(isinstance(p, Path) for p in STORES)


CLAIMS = sorted(
    p for p in paths.ROOT.glob("results/*/claims.md") if (p.parent / "results.sqlite").is_file()
)


@pytest.mark.slow
@pytest.mark.parametrize("claims", CLAIMS, ids=lambda p: p.parent.name)
def test_committed_claims_regenerate_byte_for_byte_from_the_committed_store(
    tmp_path, monkeypatch, claims
):
    """`easdst report claims results/NAME/results.sqlite -o ...` (the command the file names)."""
    from easdst.bench.claims import write_claims

    rel = Path("results") / claims.parent.name / "results.sqlite"
    (tmp_path / rel).parent.mkdir(parents=True)
    shutil.copy(claims.parent / "results.sqlite", tmp_path / rel)
    monkeypatch.chdir(tmp_path)
    write_claims([rel], tmp_path / "claims.md")
    assert (tmp_path / "claims.md").read_bytes() == claims.read_bytes()
