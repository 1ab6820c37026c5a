"""Benchmark configuration: one TOML file describes a whole grid of runs (SPEC section 7).

A config names the instances (generator presets with sizes and seeds, instance files or globs,
or synthetic compiled instances for tests), the algorithms with their parameters, the problem
variants (EA/EU), the runs per point, the time limits and the reference policy. Example::

    name = "quick"
    seed = 20261215          # root of every run's seed (numpy SeedSequence)
    runs = 3                 # runs per (instance, algorithm, variant)

    [reference]              # computed once per (instance, variant), before any heuristic
    solver = "cpsat"         # or "none": the best known solution is the reference
    time_limit = 10.0        # seconds (wall-clock cap)
    params = { max_deterministic_time = 10.0 }   # passed to the solver as params
    known = "instances/optima/small.json"       # optional: proven optima to reuse

    [[instances]]
    preset = "paper-a"       # easdst.generate presets
    tasks = [10, 15]
    seeds = [0]

    [[algorithms]]
    solver = "apso"
    variants = ["EA", "EU"]
    params = { population = 100, iterations = 100, stall = 15 }
    grid = { population = [100, 1000] }     # one algorithm setting per combination

Decisions:

* **Everything is validated on load** and errors name the file, the field and the fix.
* **Run keys** are ``instance|algorithm|setting|variant|run``. A run's seed is derived from its
  key and the config's ``seed`` only (:func:`run_seed`), never from the order in which runs are
  scheduled, so results do not depend on the backend or the number of workers.
* **The config hash** (:meth:`BenchConfig.digest`) is a hash of the normalised config; a result
  store records it and refuses to be resumed with a different config.
* A per-run ``time_limit`` is a safety cap. When it binds, the result depends on machine speed
  and load; the paper's stopping rule (15 identical bests) does not.
"""

from __future__ import annotations

import glob
import hashlib
import itertools
import json
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from easdst.errors import EasdstError
from easdst.result import Variant


class ConfigError(EasdstError):
    """A malformed benchmark configuration."""


_VARIANT_TOKENS = {
    "fixed": ("sequence", "fixed"),
    "free": ("sequence", "free"),
    "full": ("charging", "full"),
    "partial": ("charging", "partial"),
    "ea": ("energy", "aware"),
    "aware": ("energy", "aware"),
    "eu": ("energy", "unaware"),
    "unaware": ("energy", "unaware"),
}


def parse_variant(text: str, *, file: str | None = None, where: str = "variants") -> Variant:
    """A variant from a short label: ``EA``, ``EU``, ``free/partial/EA``, ``fixed/EU``, ...

    Unnamed parts take the defaults (``fixed``, ``full``, ``aware``).
    """
    parts: dict[str, str] = {}
    for token in str(text).replace(",", "/").split("/"):
        token = token.strip().lower()
        if not token:
            continue
        if token not in _VARIANT_TOKENS:
            raise ConfigError(
                f"unknown variant part {token!r} in {text!r}",
                file=file,
                field=where,
                fix="use EA, EU, or e.g. free/partial/EA",
            )
        key, value = _VARIANT_TOKENS[token]
        parts[key] = value
    return Variant(**parts)  # type: ignore[arg-type]


def energy_label(variant: Variant) -> str:
    """``EA`` or ``EU``."""
    return "EA" if variant.aware else "EU"


@dataclass(frozen=True)
class InstanceSpec:
    """One instance of the grid, not yet built.

    ``kind`` is ``preset`` (``easdst.generate.generate(preset, ...)``), ``file`` (an instance
    or compiled-instance JSON file) or ``synthetic`` (:func:`easdst.compiled.synthetic`).
    ``options`` holds the keyword arguments of that builder.
    """

    id: str
    kind: str
    options: dict[str, Any]


@dataclass(frozen=True)
class AlgorithmSpec:
    """One algorithm setting: a solver with fixed parameters, on some variants.

    ``name`` is the display name (``APSO``), ``setting`` a short text of the grid parameters
    (``population=100``; empty without a grid).
    """

    name: str
    solver: str
    setting: str
    params: dict[str, Any]
    variants: tuple[Variant, ...]
    runs: int
    time_limit: float | None

    @property
    def key(self) -> str:
        return f"{self.name}|{self.setting}"


@dataclass(frozen=True)
class ReferencePolicy:
    """How each instance's reference is computed (SPEC section 7).

    ``solver`` is an exact solver (``cpsat``, ``milp``, ...) or ``none``; ``time_limit`` its
    wall-clock budget in seconds; ``params`` are passed to it (CP-SAT: a deterministic time
    limit makes the reference reproducible across machines, see :mod:`easdst.bench.reference`).
    ``warm_start`` gives the exact solver the greedy schedule as a hint. ``known`` is a file of
    proven optima (``python -m formulation.optima``): an (instance, variant) found there with
    the same compiled digest takes that optimum instead of a new solve.
    """

    solver: str = "none"
    time_limit: float | None = 10.0
    params: dict[str, Any] = field(default_factory=dict)
    workers: int = 1
    warm_start: bool = True
    known: str | None = None

    @property
    def enabled(self) -> bool:
        return self.solver.lower() != "none"


@dataclass(frozen=True)
class RunSpec:
    """One run of the grid: an algorithm setting on an instance and variant, run number k."""

    instance: str
    algorithm: AlgorithmSpec
    variant: Variant
    run: int
    seed: int

    @property
    def key(self) -> str:
        return run_key(self.instance, self.algorithm, self.variant, self.run)


def run_key(instance: str, algorithm: AlgorithmSpec, variant: Variant, run: int) -> str:
    return f"{instance}|{algorithm.key}|{variant.label()}|{run}"


def run_seed(root: int, key: str) -> int:
    """The seed of one run: a child of ``SeedSequence(root)`` keyed by the run's key.

    The spawn key is the SHA-256 of the run key, so the seed depends on the run's identity
    only (not on how many runs there are or in which order they are scheduled).
    """
    digest = hashlib.sha256(key.encode()).digest()
    spawn_key = tuple(int.from_bytes(digest[i : i + 4], "little") for i in range(0, 16, 4))
    child = np.random.SeedSequence(entropy=int(root), spawn_key=spawn_key)
    return int(child.generate_state(1, dtype=np.uint32)[0] >> 1)  # 31 bits: any solver takes it


@dataclass(frozen=True)
class BenchConfig:
    """A parsed benchmark configuration (see the module docstring for the TOML layout)."""

    name: str
    description: str
    seed: int
    instances: tuple[InstanceSpec, ...]
    algorithms: tuple[AlgorithmSpec, ...]
    reference: ReferencePolicy
    paper_reference: str = "ga"
    source: str | None = None
    text: str = ""

    def runs(self) -> list[RunSpec]:
        """Every run of the grid, in a fixed order (instance, algorithm, variant, run)."""
        out = []
        for inst in self.instances:
            for alg in self.algorithms:
                for variant in alg.variants:
                    for k in range(alg.runs):
                        key = run_key(inst.id, alg, variant, k)
                        out.append(RunSpec(inst.id, alg, variant, k, run_seed(self.seed, key)))
        return out

    def variants(self) -> list[Variant]:
        """Every variant some algorithm runs (each gets a reference per instance)."""
        seen: dict[str, Variant] = {}
        for alg in self.algorithms:
            for v in alg.variants:
                seen.setdefault(v.label(), v)
        return list(seen.values())

    def normalised(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "seed": self.seed,
            "instances": [_portable(i) for i in self.instances],
            "algorithms": [
                {**asdict(a), "variants": [v.label() for v in a.variants]} for a in self.algorithms
            ],
            "reference": {
                **asdict(self.reference),
                "known": Path(self.reference.known).name if self.reference.known else None,
            },
            "paper_reference": self.paper_reference,
        }

    def digest(self) -> str:
        """A hash of the normalised config: what a result store is tied to."""
        text = json.dumps(self.normalised(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _portable(spec: InstanceSpec) -> dict[str, Any]:
    """An instance spec without machine-specific paths (the store checks the data's digest)."""
    data = asdict(spec)
    if spec.kind == "file":
        data["options"] = {"file": Path(spec.options["path"]).name}
    return data


# ----------------------------------------------------------------------------- loading
def load_config(path: str | Path) -> BenchConfig:
    """Read and validate a benchmark TOML file."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError:
        raise ConfigError("no such file", file=str(p)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"not valid TOML ({exc})", file=str(p)) from None
    return parse_config(data, file=str(p), base=p.parent, text=text)


def parse_config(
    data: dict[str, Any], *, file: str | None = None, base: Path | None = None, text: str = ""
) -> BenchConfig:
    """Validate a config given as a dict (the parsed TOML)."""
    known = {
        "name",
        "description",
        "seed",
        "runs",
        "time_limit",
        "reference",
        "instances",
        "algorithms",
        "report",
    }
    _no_unknown(data, known, file, "")
    name = str(data.get("name") or (Path(file).stem if file else "bench"))
    seed = _int(data.get("seed", 0), file, "seed", minimum=0)
    runs = _int(data.get("runs", 1), file, "runs", minimum=1)
    time_limit = _time(data.get("time_limit"), file, "time_limit")
    if not data.get("instances"):
        raise ConfigError("no instances", file=file, field="instances", fix="add [[instances]]")
    if not data.get("algorithms"):
        raise ConfigError("no algorithms", file=file, field="algorithms", fix="add [[algorithms]]")
    instances = _parse_instances(data["instances"], file, base or Path("."))
    algorithms = _parse_algorithms(data["algorithms"], file, runs, time_limit)
    reference = _parse_reference(data.get("reference", {}), file, base or Path("."))
    report = data.get("report", {})
    _no_unknown(report, {"paper_reference"}, file, "report")
    return BenchConfig(
        name=name,
        description=str(data.get("description", "")),
        seed=seed,
        instances=instances,
        algorithms=algorithms,
        reference=reference,
        paper_reference=str(report.get("paper_reference", "ga")),
        source=file,
        text=text,
    )


def _parse_instances(blocks: Any, file: str | None, base: Path) -> tuple[InstanceSpec, ...]:
    if not isinstance(blocks, list):
        raise ConfigError("must be an array of tables", file=file, field="instances")
    out: list[InstanceSpec] = []
    for i, block in enumerate(blocks):
        where = f"instances[{i}]"
        if not isinstance(block, dict):
            raise ConfigError("must be a table", file=file, field=where)
        kinds = [k for k in ("preset", "files", "synthetic") if k in block]
        if len(kinds) != 1:
            raise ConfigError(
                "needs exactly one of preset, files, synthetic",
                file=file,
                field=where,
                fix='e.g. preset = "paper-a" with tasks = [10, 15]',
            )
        if kinds[0] == "preset":
            out.extend(_preset_instances(block, file, where))
        elif kinds[0] == "files":
            out.extend(_file_instances(block, file, where, base))
        else:
            out.extend(_synthetic_instances(block, file, where))
    ids = [s.id for s in out]
    dupes = sorted({x for x in ids if ids.count(x) > 1})
    if dupes:
        raise ConfigError(
            f"instance ids repeat: {', '.join(dupes)}",
            file=file,
            field="instances",
            fix="give each block a distinct `label`",
        )
    return tuple(out)


def _listify(value: Any) -> list[Any]:
    if value is None:
        return [None]
    return list(value) if isinstance(value, list | tuple) else [value]


def _preset_instances(block: dict[str, Any], file: str | None, where: str) -> list[InstanceSpec]:
    _no_unknown(
        block, {"preset", "robots", "tasks", "orders", "seeds", "knobs", "label"}, file, where
    )
    preset = str(block["preset"])
    knobs = block.get("knobs", {})
    if not isinstance(knobs, dict):
        raise ConfigError("must be a table", file=file, field=f"{where}.knobs")
    label = str(block.get("label", preset))
    out = []
    grid = itertools.product(
        _listify(block.get("robots")),
        _listify(block.get("tasks")),
        _listify(block.get("orders")),
        _listify(block.get("seeds", [0])),
    )
    for robots, tasks, orders, seed in grid:
        for key, value in (("robots", robots), ("tasks", tasks), ("orders", orders)):
            if value is not None:
                _int(value, file, f"{where}.{key}", minimum=1)
        _int(seed, file, f"{where}.seeds", minimum=0)
        parts = [label]
        parts += [f"n{robots}"] if robots is not None else []
        parts += [f"m{tasks}"] if tasks is not None else []
        parts += [f"o{orders}"] if orders is not None else []
        parts.append(f"s{seed}")
        options = {
            "preset": preset,
            "robots": robots,
            "tasks": tasks,
            "orders": orders,
            "seed": seed,
            **knobs,
        }
        out.append(InstanceSpec("-".join(parts), "preset", options))
    return out


def _file_instances(
    block: dict[str, Any], file: str | None, where: str, base: Path
) -> list[InstanceSpec]:
    _no_unknown(block, {"files", "label"}, file, where)
    out = []
    for pattern in _listify(block["files"]):
        pat = Path(str(pattern))
        candidates = (
            [pat] if pat.is_absolute() else [Path.cwd() / pat, base / pat, base.parent / pat]
        )
        matches: list[str] = []
        for cand in candidates:
            matches = sorted(glob.glob(str(cand)))
            if matches:
                break
        if not matches:
            raise ConfigError(
                f"no file matches {pattern!r} (relative to the working directory, the config's folder or its parent)",
                file=file,
                field=f"{where}.files",
            )
        for m in matches:
            out.append(InstanceSpec(Path(m).stem, "file", {"path": str(Path(m).resolve())}))
    return out


def _synthetic_instances(block: dict[str, Any], file: str | None, where: str) -> list[InstanceSpec]:
    _no_unknown(block, {"synthetic", "seeds", "label"}, file, where)
    kwargs = block["synthetic"]
    if not isinstance(kwargs, dict):
        raise ConfigError("must be a table", file=file, field=f"{where}.synthetic")
    label = str(block.get("label", "synthetic"))
    out = []
    for seed in _listify(block.get("seeds", [0])):
        _int(seed, file, f"{where}.seeds", minimum=0)
        r, t = kwargs.get("robots", 2), kwargs.get("tasks", 5)
        out.append(
            InstanceSpec(f"{label}-n{r}-m{t}-s{seed}", "synthetic", {**kwargs, "seed": seed})
        )
    return out


def _parse_algorithms(
    blocks: Any, file: str | None, runs: int, time_limit: float | None
) -> tuple[AlgorithmSpec, ...]:
    from easdst.solvers import SOLVERS, split_name

    if not isinstance(blocks, list):
        raise ConfigError("must be an array of tables", file=file, field="algorithms")
    out: list[AlgorithmSpec] = []
    for i, block in enumerate(blocks):
        where = f"algorithms[{i}]"
        if not isinstance(block, dict) or "solver" not in block:
            raise ConfigError("needs a solver", file=file, field=where, fix='solver = "apso"')
        _no_unknown(
            block,
            {"solver", "name", "variants", "params", "grid", "runs", "time_limit"},
            file,
            where,
        )
        solver = str(block["solver"])
        if split_name(solver)[0] not in SOLVERS:
            raise ConfigError(
                f"unknown solver {solver!r}",
                file=file,
                field=f"{where}.solver",
                fix="use one of " + ", ".join(SOLVERS),
            )
        name = str(block.get("name", split_name(solver)[0].upper()))
        variants = tuple(
            parse_variant(v, file=file, where=f"{where}.variants")
            for v in _listify(block.get("variants", ["EA"]))
        )
        params = dict(block.get("params", {}))
        grid = block.get("grid", {})
        if not isinstance(grid, dict):
            raise ConfigError("must be a table of lists", file=file, field=f"{where}.grid")
        alg_runs = _int(block.get("runs", runs), file, f"{where}.runs", minimum=1)
        limit = _time(block.get("time_limit", time_limit), file, f"{where}.time_limit")
        keys = sorted(grid)
        for combo in itertools.product(*(_listify(grid[k]) for k in keys)):
            setting = ",".join(f"{k}={v}" for k, v in zip(keys, combo, strict=True))
            merged = {**params, **dict(zip(keys, combo, strict=True))}
            out.append(AlgorithmSpec(name, solver, setting, merged, variants, alg_runs, limit))
    keys_seen = [a.key for a in out]
    dupes = sorted({k for k in keys_seen if keys_seen.count(k) > 1})
    if dupes:
        raise ConfigError(
            f"algorithm settings repeat: {', '.join(dupes)}",
            file=file,
            field="algorithms",
            fix="give each block a distinct `name`",
        )
    return tuple(out)


def _parse_reference(block: Any, file: str | None, base: Path) -> ReferencePolicy:
    if not isinstance(block, dict):
        raise ConfigError("must be a table", file=file, field="reference")
    _no_unknown(
        block,
        {"solver", "time_limit", "params", "workers", "warm_start", "known"},
        file,
        "reference",
    )
    solver = str(block.get("solver", "none"))
    if solver.lower() != "none":
        from easdst.solvers import SOLVERS, split_name

        if split_name(solver)[0] not in SOLVERS:
            raise ConfigError(
                f"unknown solver {solver!r}",
                file=file,
                field="reference.solver",
                fix='use "cpsat", "milp" or "none"',
            )
    return ReferencePolicy(
        solver=solver,
        time_limit=_time(block.get("time_limit", 10.0), file, "reference.time_limit"),
        params=dict(block.get("params", {})),
        workers=_int(block.get("workers", 1), file, "reference.workers", minimum=1),
        warm_start=bool(block.get("warm_start", True)),
        known=_known_path(block.get("known"), file, base),
    )


def _known_path(value: Any, file: str | None, base: Path) -> str | None:
    if value is None:
        return None
    p = Path(str(value))
    for cand in [p] if p.is_absolute() else [Path.cwd() / p, base / p, base.parent / p]:
        if cand.is_file():
            return str(cand.resolve())
    raise ConfigError(
        f"no such file {value!r} (relative to the working directory or the config)",
        file=file,
        field="reference.known",
        fix="run `python -m formulation.optima` first, or drop `known`",
    )


# ----------------------------------------------------------------------------- checks
def _no_unknown(block: dict[str, Any], known: set[str], file: str | None, where: str) -> None:
    unknown = sorted(set(block) - known)
    if unknown:
        raise ConfigError(
            f"unknown key(s) {', '.join(unknown)}",
            file=file,
            field=where or "(top level)",
            fix="use " + ", ".join(sorted(known)),
        )


def _int(value: Any, file: str | None, where: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"must be an integer >= {minimum}, got {value!r}", file=file, field=where)
    return int(value)


def _time(value: Any, file: str | None, where: str) -> float | None:
    if value is None or value == "none":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or value <= 0:
        raise ConfigError(
            f"must be a positive number of seconds, got {value!r}", file=file, field=where
        )
    return float(value)
