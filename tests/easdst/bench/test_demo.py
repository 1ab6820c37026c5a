"""`easdst demo` (the main job): files written, CP-SAT at ORE 0, heuristics at ORE >= 0."""

from easdst.bench.demo import run_demo


def test_demo_writes_its_files_and_measures_heuristics_against_the_optimum(tmp_path):
    rows = run_demo(tmp_path, runs=2)
    for name in (
        "map.png",
        "gantt-optimum.png",
        "gantt-best-heuristic.png",
        "report.md",
        "instance.json",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    exact = {r.energy: r for r in rows if r.solver == "cpsat"}
    assert exact["aware"].ore == 0.0 and exact["unaware"].ore == 0.0
    heuristics = [r for r in rows if r.solver != "cpsat"]
    assert {r.solver for r in heuristics} == {"apso", "pso", "ga"}
    for r in heuristics:
        assert r.best is not None and r.ore is not None and r.ore >= 0.0
        assert r.best >= exact[r.energy].best
    assert "ORE" in (tmp_path / "report.md").read_text()
