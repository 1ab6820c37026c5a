"""``benchmarks.equal_time``: a protocol run in several sessions (``--resume``)."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from benchmarks.equal_time import VARIANT, _write_csv, case_of, main
from easdst.bench.store import ReferenceRow, ResultStore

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


def test_a_killed_run_resumes_from_the_last_whole_budget_block(tmp_path: Path):
    two = [*TINY[:1], "0.05", "0.1", *TINY[2:]]  # two wall-time budgets
    main([*two, "--out", str(tmp_path)])
    full = _rows(tmp_path)
    kept = [r for r in full if not (r["method"] == "ig" and float(r["budget"]) == 0.1)]
    _write_csv(tmp_path / "runs.csv", kept)  # as if killed in block 0.1 s
    main([*two, "--out", str(tmp_path), "--resume"])
    again = _rows(tmp_path)
    assert again[: len(kept)] == kept  # the finished block is not rerun
    assert [r["method"] for r in again].count("greedy") == 1
    assert sorted((r["method"], r["budget"]) for r in again) == sorted(
        (r["method"], r["budget"]) for r in full
    )


def test_shards_split_the_instances_and_combine_into_one_analysis(tmp_path: Path):
    args = [*TINY[:8], "10", "15", "20", *TINY[9:]]  # three instances
    main([*args, "--out", str(tmp_path / "s0"), "--shard", "0/2"])
    main([*args, "--out", str(tmp_path / "s1"), "--shard", "1/2"])
    s0 = {r["instance"] for r in _rows(tmp_path / "s0")}
    s1 = {r["instance"] for r in _rows(tmp_path / "s1")}
    assert s0 == {"A-10-s0", "A-20-s0"} and s1 == {"A-15-s0"}
    with pytest.raises(SystemExit, match="shards 0..N-1"):
        main(["--out", str(tmp_path / "all"), "--combine", str(tmp_path / "s0")])
    main(["--out", str(tmp_path / "all"), "--combine", str(tmp_path / "s0"), str(tmp_path / "s1")])
    assert {r["instance"] for r in _rows(tmp_path / "all")} == s0 | s1
    summary = (tmp_path / "all" / "summary.md").read_text()
    assert all(f"| {i} |" in summary for i in s0 | s1)
    assert "Interim" not in summary
    with pytest.raises(SystemExit, match="K/N"):
        main([*args, "--out", str(tmp_path / "bad"), "--shard", "2"])
    # a shard still running: its unfinished instance is left out, and the summary says so
    rows = [r for r in _rows(tmp_path / "s0") if r["instance"] != "A-20-s0" or r["method"] != "ig"]
    _write_csv(tmp_path / "s0" / "runs.csv", rows)
    main(["--out", str(tmp_path / "part"), "--combine", str(tmp_path / "s0"), str(tmp_path / "s1")])
    summary = (tmp_path / "part" / "summary.md").read_text()
    assert summary.startswith("**Interim, not the result**: the 2 of 3 instances")
    assert "| A-20-s0 |" not in summary and "| A-15-s0 |" in summary
    assert not (tmp_path / "part" / "runs.csv").exists()  # the shards hold the data


def test_a_stored_reference_joins_by_digest_as_best_known_and_bound(tmp_path: Path):
    main([*TINY, "--out", str(tmp_path), "--references"])  # no store: the runs alone
    rows = _rows(tmp_path)
    greedy = next(r["objective"] for r in rows if r["method"] == "greedy")
    best = min(int(r["objective"]) for r in rows)
    assert f"| A-10-s0 | {greedy} | {best} | - | {best} | - |  |" in _summary(tmp_path)
    store = ResultStore(tmp_path / "refs.sqlite")
    store.put_instance("mine", {"name": "mine", "digest": case_of("A", 10, 0).compiled.digest()})
    store.put_instance("other", {"name": "other", "digest": "0" * 16})
    ref = best - 7  # better than every run: it is the best known
    store.put_reference(ReferenceRow("mine", VARIANT, "aware", "lbbd", "feasible", ref, ref - 30))
    # the EU variant's bound holds for EA (a relaxation): here it closes the gap
    store.put_reference(ReferenceRow("mine", "fixed/EU", "unaware", "cpsat", "optimal", ref, ref))
    store.put_reference(ReferenceRow("other", VARIANT, "aware", "lbbd", "optimal", 2, 2))
    store.close()
    refs = ["--references", str(tmp_path / "refs.sqlite")]
    main([*TINY, "--out", str(tmp_path), "--analyse-only", *refs])
    text = f"{ref} (optimal; lbbd; EU cpsat)"
    assert f"| A-10-s0 | {greedy} | {best} | {text} | {ref} | {ref} | 0.00 |" in _summary(tmp_path)
    ig = next(x for x in _summary(tmp_path).splitlines() if x.startswith("| ig |"))
    ore, gap = float(ig.split("|")[2]), float(ig.split("|")[5])
    assert ore == pytest.approx(100 * (best - ref) / ref, abs=0.005) and gap > 0


def _summary(out: Path) -> str:
    return (out / "summary.md").read_text()


def test_a_pause_file_holds_the_run_between_runs_until_it_is_removed(tmp_path: Path):
    import threading
    import time

    from benchmarks.equal_time import wait_while_paused

    (tmp_path / "PAUSE").touch()
    waiter = threading.Thread(target=wait_while_paused, args=(tmp_path, 0.01))
    waiter.start()
    time.sleep(0.2)
    assert waiter.is_alive()  # held
    (tmp_path / "PAUSE").unlink()
    waiter.join(timeout=5)
    assert not waiter.is_alive()


@pytest.mark.parametrize(
    ("stop", "logged"), [(KeyboardInterrupt, "stopped"), (RuntimeError, "failed")]
)
def test_a_stopped_or_failed_session_is_logged_and_keeps_its_finished_blocks(
    tmp_path: Path, monkeypatch, stop, logged
):
    import benchmarks.equal_time as et

    real = et.run_heuristic

    def stop_in_the_second_block(case, method, budget, seed, warm=None):
        if budget == ("seconds", 0.1):
            raise stop  # KeyboardInterrupt: as SIGTERM does; RuntimeError: a solver's bug
        return real(case, method, budget, seed, warm)

    monkeypatch.setattr(et, "run_heuristic", stop_in_the_second_block)
    two = [*TINY[:1], "0.05", "0.1", *TINY[2:]]
    with pytest.raises(SystemExit if stop is KeyboardInterrupt else stop) as raised:
        main([*two, "--out", str(tmp_path)])
    if stop is KeyboardInterrupt:
        assert raised.value.code == 130
    kept = _rows(tmp_path)
    assert {float(r["budget"]) for r in kept if r["method"] == "ig"} == {0.05}
    with (tmp_path / "sessions.csv").open() as fh:
        (session,) = list(csv.DictReader(fh))
    assert int(session["rows_after"]) == len(kept) and logged in session["load_start_end"]


def test_ig_against_a_method_carries_a_bootstrap_interval_and_an_exact_wilcoxon_test():
    from benchmarks.equal_time import _wilcoxon_table

    inst = [f"A-20-s{k}" for k in range(6)]
    rows = [{"instance": i, "method": "ig", "objective": "90"} for i in inst]
    rows += [{"instance": i, "method": "ga", "objective": str(100 + k)} for k, i in enumerate(inst)]
    line = _wilcoxon_table(rows, ["ig", "ga"], inst)[-1].split("|")
    assert line[1:4] == [" ga ", " 6 ", " 6 "]  # six instances, ig better on all
    assert line[4].strip().startswith("-") and "[" in line[4]  # mean difference and its CI
    # six negative differences, no ties: the exact two-sided p is 2 / 2^6; Holm of one test
    assert float(line[7]) == pytest.approx(2 / 64, rel=0.01) == float(line[8])


def test_rerun_replaces_one_methods_rows_and_keeps_the_others(tmp_path: Path):
    two = [*TINY[:-1], "ig", "apso-tuned"]
    main([*two, "--out", str(tmp_path)])
    before = _rows(tmp_path)
    main([*two, "--out", str(tmp_path), "--resume", "--rerun", "ig"])
    after = _rows(tmp_path)
    kept = [r for r in before if r["method"] != "ig"]
    assert [r for r in after if r["method"] != "ig"] == kept  # not rerun, not lost
    assert sorted(r["run"] for r in after if r["method"] == "ig") == ["0"]  # once, not twice
    assert len(after) == len(before)


def test_a_block_without_cpsat_ig_reruns_ig_whose_schedule_is_its_hint():
    from argparse import Namespace

    from benchmarks.equal_time import METHODS, _todo

    args = Namespace(methods=METHODS, no_cpsat=False)
    block = ("A-20-s0", "seconds", 1.0)
    done = {(*block, m) for m in [*METHODS, "cpsat-greedy"]}
    assert _todo(args, done, "A-20-s0", ("seconds", 1.0)) == {"cpsat-ig", "ig"}
    assert _todo(args, done | {(*block, "cpsat-ig")}, "A-20-s0", ("seconds", 1.0)) == set()
    decodes = {("A-20-s0", "decodes", 1e5, m) for m in METHODS}  # no CP-SAT at decode budgets
    assert _todo(args, decodes, "A-20-s0", ("decodes", 1e5)) == set()


def test_the_free_sequence_check_fails_where_a_heuristic_finds_nothing_but_greedy_does(
    tmp_path: Path,
):
    from benchmarks.equal_time import _free_check_lines

    path = tmp_path / "free-sequences.csv"
    assert _free_check_lines(path) == []  # no --free-check in this run: no line
    table = [
        {"instance": "A-20-s0", "greedy": "feasible", "method": "ga", "status": "feasible"},
        {"instance": "B-9-s0", "greedy": "no_solution", "method": "ga", "status": "no_solution"},
    ]
    _write_csv(path, table)
    assert _free_check_lines(path)[-1] == "- met on every instance"  # greedy found none either
    pso = {"instance": "A-20-s0", "greedy": "feasible", "method": "pso", "status": "no_solution"}
    _write_csv(path, [*table, pso])
    assert _free_check_lines(path)[-1] == "- NOT met: A-20-s0 pso (no_solution)"
