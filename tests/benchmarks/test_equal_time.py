"""``benchmarks.equal_time``: a protocol run in several sessions (``--resume``)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from benchmarks.equal_time import main

TINY = ["--seconds", "0.05", "--decodes", "--runs", "1", "--seeds", "1", "--a-sizes", "10"]
TINY += ["--b-sizes", "--no-validation", "--no-cpsat", "--methods", "ig"]


def _rows(out: Path) -> list[dict]:
    with (out / "runs.csv").open() as fh:
        return list(csv.DictReader(fh))


def test_a_resumed_protocol_skips_finished_instances_and_sums_the_sessions(tmp_path: Path):
    main([*TINY, "--out", str(tmp_path)])
    first = _rows(tmp_path)
    assert {r["method"] for r in first} == {"greedy", "ig"}
    main([*TINY, "--out", str(tmp_path), "--resume"])
    assert _rows(tmp_path) == first  # nothing rerun, nothing lost
    with (tmp_path / "sessions.csv").open() as fh:
        sessions = list(csv.DictReader(fh))
    assert len(sessions) == 2
    total = sum(float(s["minutes"]) for s in sessions)
    assert f"Wall time {total:.1f} min" in (tmp_path / "summary.md").read_text()


def test_resuming_with_another_protocol_is_refused(tmp_path: Path):
    main([*TINY, "--out", str(tmp_path)])
    with pytest.raises(SystemExit, match="another protocol"):
        main([*TINY[:-1], "apso-tuned", "--out", str(tmp_path), "--resume"])
