"""Benchmark configs: validation, grid expansion, and seeds that depend on run keys only."""

from __future__ import annotations

import pytest

from easdst.bench.config import ConfigError, load_config, parse_config, parse_variant, run_seed
from tests import paths

DATA = paths.DATA
BENCH = paths.BENCH


def _config(**changes):
    data = {
        "name": "t",
        "seed": 3,
        "runs": 2,
        "instances": [{"synthetic": {"robots": 2, "tasks": 4}, "seeds": [0, 1]}],
        "algorithms": [
            {
                "solver": "apso",
                "variants": ["EA", "EU"],
                "params": {"iterations": 5},
                "grid": {"population": [10, 20]},
            }
        ],
    }
    data.update(changes)
    return parse_config(data)


def test_grid_expands_to_instances_times_settings_times_variants_times_runs():
    cfg = _config()
    runs = cfg.runs()
    assert len(runs) == 2 * 2 * 2 * 2
    assert len({r.key for r in runs}) == len(runs)
    assert {a.params["population"] for a in cfg.algorithms} == {10, 20}
    assert all(a.params["iterations"] == 5 for a in cfg.algorithms)


def test_run_seed_depends_on_the_run_key_not_on_the_rest_of_the_grid():
    small = {r.key: r.seed for r in _config().runs()}
    bigger = _config(
        instances=[{"synthetic": {"robots": 2, "tasks": 4}, "seeds": [5, 0, 1, 7]}], runs=4
    )
    big = {r.key: r.seed for r in bigger.runs()}
    assert all(big[k] == s for k, s in small.items())
    assert len(set(big.values())) == len(big)  # distinct runs get distinct seeds
    assert run_seed(3, "a") != run_seed(4, "a")


def test_config_hash_changes_with_the_grid_and_not_with_comments():
    a = _config()
    assert a.digest() == _config().digest()
    assert a.digest() != _config(runs=3).digest()


def test_variant_labels_parse_to_the_named_variant():
    assert parse_variant("EA").label() == "fixed/full/EA"
    assert parse_variant("EU").label() == "fixed/EU"
    assert parse_variant("free/partial/EA").label() == "free/partial/EA"
    with pytest.raises(ConfigError, match="variants"):
        parse_variant("ea/sometimes")


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"runz": 3}, "runz"),
        ({"runs": 0}, "runs"),
        ({"algorithms": [{"solver": "nope"}]}, "algorithms[0].solver"),
        ({"instances": [{"preset": "paper-a", "synthetic": {}}]}, "instances[0]"),
        ({"instances": [{"files": "no/such/*.json"}]}, "instances[0].files"),
        ({"reference": {"solver": "cpsat", "time_limit": -1}}, "reference.time_limit"),
    ],
)
def test_bad_config_names_the_field(changes, field):
    with pytest.raises(ConfigError) as info:
        _config(**changes)
    assert info.value.field == field


@pytest.mark.parametrize(
    ("algorithm", "field"),
    [
        ('solver = "cpsat"\nparams = { num_workers = "two" }', "params.num_workers"),
        ('solver = "ig"\nparams = { temperature = nan }', "params.temperature"),
        ('solver = "ga"\ngrid = { mutation = [0.1, 2.0] }', "params.mutation"),
    ],
)
def test_algorithm_params_go_through_the_solvers_model_at_load(tmp_path, algorithm, field):
    path = tmp_path / "bad.toml"
    path.write_text(
        'name = "t"\n[[instances]]\nsynthetic = { robots = 2, tasks = 4 }\nseeds = [0]\n'
        f"[[algorithms]]\n{algorithm}\n"
    )
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert info.value.field == f"algorithms[0].{field}"
    assert str(path) in str(info.value)
    assert algorithm.split('"')[1] in info.value.detail  # the solver is named


def test_reference_chain_params_are_checked_and_kept_as_written():
    chain = [{"solver": "cpsat", "time_limit": 5, "params": {"symmetry": "false"}}]
    cfg = _config(reference={"chain": chain})
    assert cfg.reference.chain[0].params == {"symmetry": "false"}  # digests stay as before
    with pytest.raises(ConfigError) as info:
        _config(reference={"chain": [{**chain[0], "params": {"symmetry": "maybe"}}]})
    assert info.value.field == "reference.chain[0].params.symmetry"


def test_repeated_instance_ids_are_refused():
    block = {"synthetic": {"robots": 2, "tasks": 4}, "seeds": [0]}
    with pytest.raises(ConfigError, match="repeat"):
        _config(instances=[block, block])


SCHEDULING_CONFIGS = [
    p for p in sorted(BENCH.glob("*.toml")) if not p.name.startswith(("swarm-", "navigation-"))
] + sorted(DATA.glob("bench-*.toml"))


@pytest.mark.parametrize("path", SCHEDULING_CONFIGS, ids=lambda p: p.name)
def test_shipped_configs_load(path):
    if path.name == "exact-small.toml" and not list(
        (BENCH.parent / "instances/small").glob("*.json")
    ):
        pytest.skip("instances/small not shipped yet")
    cfg = load_config(path)
    assert cfg.runs()


def test_paper_scenario_a_is_the_grid_of_the_source():
    cfg = load_config(BENCH / "paper-scenario-a.toml")
    tasks = sorted({i.options["tasks"] for i in cfg.instances})
    assert tasks == list(range(10, 81, 5))
    assert all(i.options["preset"] == "paper-a" for i in cfg.instances)  # paper-a: N = 6
    assert {a.name for a in cfg.algorithms} == {"APSO", "PSO", "GA"}
    assert {a.params["population"] for a in cfg.algorithms} == {100, 1000}
    assert all(a.runs == 25 for a in cfg.algorithms)
    assert all(
        {v.label() for v in a.variants} == {"fixed/full/EA", "fixed/EU"} for a in cfg.algorithms
    )
    assert len(cfg.runs()) == 15 * 3 * 2 * 2 * 25
