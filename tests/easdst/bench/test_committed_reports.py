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


CLAIMS = sorted(paths.ROOT.glob("results/*/claims.md")) + sorted(
    paths.ROOT.glob("results/claims.md")
)


def _claims_stores(claims: Path) -> list[Path]:
    """The stores a claims file names in its "Made by `easdst report claims ...`" line."""
    line = next(x for x in claims.read_text().splitlines() if x.startswith("Made by"))
    command = line.split("`")[1].split()
    assert command[:3] == ["easdst", "report", "claims"], line
    return [Path(p) for p in command[3:]]


@pytest.mark.slow
@pytest.mark.parametrize("claims", CLAIMS, ids=lambda p: p.parent.name)
def test_committed_claims_regenerate_byte_for_byte_from_the_committed_stores(
    tmp_path, monkeypatch, claims
):
    """`easdst report claims STORE...` (the command the file names), run on copies."""
    from easdst.bench.claims import write_claims

    stores = _claims_stores(claims)
    for rel in stores:
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(paths.ROOT / rel, tmp_path / rel)  # the claims never write into a store
    monkeypatch.chdir(tmp_path)
    write_claims(stores, tmp_path / "claims.md")
    assert (tmp_path / "claims.md").read_bytes() == claims.read_bytes()
