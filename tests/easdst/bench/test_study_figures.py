"""Study figures: certified gap with bands, anytime curves, EA versus EU executed makespan."""

from __future__ import annotations

import pytest

from easdst.bench import study_figures
from easdst.bench.metrics import attach_references, runs_frame
from easdst.bench.report import write_report
from easdst.bench.store import ResultStore
from easdst.bench.study_tables import instance_values
from tests.easdst.bench.study_store import make_study_store


@pytest.fixture(scope="module")
def frames(tmp_path_factory):
    path = make_study_store(tmp_path_factory.mktemp("fig") / "s.sqlite", seeds=3, runs=2)
    with ResultStore.open(path) as store:
        runs = attach_references(runs_frame(store.runs(), store.instances()), store.references())
    return path, runs, instance_values(runs)


def test_each_figure_is_a_small_png(frames, tmp_path):
    _, runs, values = frames
    paths = [
        study_figures.certified_gap(values, tmp_path),
        study_figures.anytime(runs, tmp_path),
        study_figures.ea_versus_eu(values, tmp_path),
    ]
    for path in paths:
        assert path is not None and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert path.stat().st_size < 200_000


def test_the_incumbent_at_a_time_is_the_best_so_far_and_nan_before_the_first():
    import numpy as np

    trace = [[1.0, 120.0], [2.0, 130.0], [3.0, 100.0]]
    got = study_figures._trace_at(trace, np.array([0.5, 1.0, 2.5, 9.0]))
    assert np.isnan(got[0]) and got[1:].tolist() == [120.0, 120.0, 100.0]


def test_nothing_to_draw_gives_no_file(frames, tmp_path):
    _, runs, values = frames
    assert study_figures.ea_versus_eu(values[values["energy"] == "EA"], tmp_path) is None
    assert study_figures.anytime(runs.assign(incumbents=None), tmp_path) is None


def test_the_report_links_the_study_figures(frames, tmp_path):
    path, _, _ = frames
    out, _ = write_report(path, tmp_path / "rep")
    text = (out / "report.md").read_text()
    for name in ("certified-gap.png", "anytime.png", "ea-eu-executed.png"):
        assert f"figures/{name}" in text and (out / "figures" / name).exists()


def test_penalty_scale_incumbents_are_not_averaged_into_the_anytime_curve(frames):
    import numpy as np

    _, runs, _ = frames
    spiked = runs.copy()
    spiked["incumbents"] = [
        [[0.0, 1e9], *trace] if isinstance(trace, list) else trace for trace in spiked["incumbents"]
    ]
    axis, size, grid, curves = study_figures.anytime_curves(spiked)
    assert (axis, size) == ("n_tasks", 20) and grid.size == 200
    assert curves and all(np.nanmax(c) < 100.0 for c in curves.values())
    # the synthetic IG trace ends 1-2 % above its reference (study_store: offset 0.01)
    assert 1.0 <= curves["IG"][-1] <= 2.0
