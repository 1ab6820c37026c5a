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
    # or, instead of solver/time_limit/params, a chain (each warm-started by the best so far)
    # and the bound ladder:
    # bounds = true
    # bounds_time_limit = 10.0
    # [[reference.chain]]
    # solver = "ig"
    # time_limit = 20.0
    # [[reference.chain]]
    # solver = "lbbd"
    # time_limit = 60.0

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

* **Everything is validated on load** (pydantic models :class:`BenchFile` and friends, through
  the study engine's :func:`easdst.bench.engine.validate_config`) and errors name the file, the
  field and the fix: solver names, back ends (``milp:gurobi`` must be installed) and every
  parameter through the registry's :func:`easdst.solvers.check_solver`, i.e. the solver's own
  params model (a misspelled, mistyped, NaN or out-of-range param is refused, not ignored; the
  params are kept as written, so run keys and the config hash do not change), generator knobs and sizes through
  :func:`easdst.generate.check_request`, empty grid lists, and a ``name`` with a path separator
  (it becomes the folder ``results/<name>/``).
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
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, StrictInt, model_validator

from easdst.bench.engine import ConfigError, read_toml, validate_config
from easdst.result import Variant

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
    work: float | None = None

    @property
    def key(self) -> str:
        return f"{self.name}|{self.setting}"


@dataclass(frozen=True)
class ChainStep:
    """One solver of the reference chain: a registry solver, its wall-clock budget and params.

    ``max_tasks`` runs the step only on instances with at most that many tasks (e.g. a long
    CP-SAT proof attempt where it can prove; ``None``: every instance). ``name`` is the
    source's name in the store (default: the solver), so one solver may appear twice, e.g. a
    short run everywhere and a long one on small instances. ``energy`` (``aware`` or
    ``unaware``) runs it only on that energy variant (e.g. CP-SAT where it proves the EU
    references and ``lbbd``'s early rush does not apply).
    """

    solver: str
    time_limit: float | None = 10.0
    params: dict[str, Any] = field(default_factory=dict)
    max_tasks: int | None = None
    name: str | None = None
    energy: str | None = None
    work: float | None = None

    @property
    def key(self) -> str:
        """The source's name: ``name`` if given, else the solver."""
        return self.name or self.solver

    def applies(self, n_tasks: int, energy: str | None = None) -> bool:
        """Whether this step runs on an instance with ``n_tasks`` tasks and on ``energy``."""
        fits = self.max_tasks is None or n_tasks <= self.max_tasks
        return fits and (self.energy is None or energy is None or energy == self.energy)


@dataclass(frozen=True)
class ReferencePolicy:
    """How each instance's reference is computed (SPEC section 7, :mod:`easdst.bench.reference`).

    ``solver`` is an exact solver (``cpsat``, ``milp``, ...) or ``none``; ``time_limit`` its
    wall-clock budget in seconds; ``params`` are passed to it (CP-SAT: a deterministic time
    limit makes the reference reproducible across machines, see :mod:`easdst.bench.reference`).
    ``chain`` replaces that single solver by several (``[[reference.chain]]``), run in order,
    each warm-started with the best schedule found so far. ``warm_start`` computes the greedy
    schedule first (a source of its own and the first hint). ``bounds`` runs the bound ladder
    (:func:`formulation.bounds.bound_ladder`) with ``bounds_time_limit`` seconds for its
    optional rungs. ``known`` is a file of proven optima (``python -m formulation.optima``): an
    (instance, variant) found there with the same compiled digest takes that optimum instead
    of a new solve.
    """

    solver: str = "none"
    time_limit: float | None = 10.0
    params: dict[str, Any] = field(default_factory=dict)
    workers: int = 1
    warm_start: bool = True
    known: str | None = None
    chain: tuple[ChainStep, ...] = ()
    bounds: bool = False
    bounds_time_limit: float | None = 10.0
    work: float | None = None
    bounds_work: float | None = None

    @property
    def enabled(self) -> bool:
        return bool(self.steps()) or self.bounds

    def steps(self) -> tuple[ChainStep, ...]:
        """The solvers to run, in order: the chain, else the single ``solver`` (if any)."""
        if self.chain:
            return self.chain
        if self.solver.lower() == "none":
            return ()
        return (ChainStep(self.solver, self.time_limit, dict(self.params), work=self.work),)

    @property
    def label(self) -> str:
        """The ``refs.solver`` text: the single solver's name, or the chain joined by ``>``."""
        names = [s.key for s in self.steps()] + (["bounds"] if self.bounds else [])
        return ">".join(names) or "none"

    def normalised(self) -> dict[str, Any]:
        """The policy as hashed; new fields left at their defaults stay out, so the digest of
        every config written before the chain existed is unchanged."""
        data = asdict(self)
        data["known"] = Path(self.known).name if self.known else None
        if not self.chain:
            del data["chain"]
        for step in data.get("chain", []):
            for key in ("max_tasks", "name", "energy", "work"):
                if step[key] is None:
                    del step[key]
        for key in ("work", "bounds_work"):
            if data[key] is None:
                del data[key]
        if not self.bounds:
            del data["bounds"], data["bounds_time_limit"]
            data.pop("bounds_work", None)
        return data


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
            "algorithms": [_normalised_algorithm(a) for a in self.algorithms],
            "reference": self.reference.normalised(),
            "paper_reference": self.paper_reference,
        }

    def digest(self) -> str:
        """A hash of the normalised config: what a result store is tied to."""
        text = json.dumps(self.normalised(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _normalised_algorithm(alg: AlgorithmSpec) -> dict[str, Any]:
    """An algorithm as hashed; ``work`` only when given (digests of older configs unchanged)."""
    data = {**asdict(alg), "variants": [v.label() for v in alg.variants]}
    if data["work"] is None:
        del data["work"]
    return data


def _portable(spec: InstanceSpec) -> dict[str, Any]:
    """An instance spec without machine-specific paths (the store checks the data's digest)."""
    data = asdict(spec)
    if spec.kind == "file":
        data["options"] = {"file": Path(spec.options["path"]).name}
    return data


# ----------------------------------------------------------------------------- the file
def _seconds(value: Any) -> Any:
    """``"none"`` means no limit; booleans are not numbers of seconds."""
    if value == "none":
        return None
    if isinstance(value, bool):
        raise ValueError("must be a number of seconds, not a boolean")
    if isinstance(value, int | float) and not math.isfinite(value):
        raise ValueError('must be a finite number of seconds (or "none" for no limit)')
    return value


Seconds = Annotated[float | None, BeforeValidator(_seconds), Field(gt=0)]
#: A deterministic work budget (SPEC 13; the solver's unit, :data:`easdst.stop.WORK_UNITS`).
Work = Annotated[float | None, BeforeValidator(_seconds), Field(gt=0, le=1e12)]
Count = Annotated[StrictInt, Field(ge=1)]
Seed = Annotated[StrictInt, Field(ge=0)]
OneOrMany = Any  # a value or a list of values (expanded by _listify)


class _Block(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PresetBlock(_Block):
    """Generator instances: ``preset`` with lists of sizes and seeds, extra generator knobs."""

    preset: str
    robots: OneOrMany = None
    tasks: OneOrMany = None
    orders: OneOrMany = None
    seeds: OneOrMany = Field(default_factory=lambda: [0])
    knobs: dict[str, Any] = Field(default_factory=dict)
    label: str | None = None


class FilesBlock(_Block):
    """Instance (or compiled-instance) files: a path or glob, or a list of them."""

    files: str | list[str]
    label: str | None = None


class SyntheticBlock(_Block):
    """Synthetic compiled instances (:func:`easdst.compiled.synthetic`) for tests."""

    synthetic: dict[str, Any]
    seeds: OneOrMany = Field(default_factory=lambda: [0])
    label: str | None = None


class InstanceBlock(_Block):
    """One ``[[instances]]`` table: exactly one of ``preset``, ``files``, ``synthetic``."""

    model_config = ConfigDict(extra="allow")

    @model_validator(mode="before")
    @classmethod
    def _one_kind(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            raise ValueError("must be a table")
        kinds = [k for k in ("preset", "files", "synthetic") if k in data]
        if len(kinds) != 1:
            raise ValueError(
                "needs exactly one of preset, files, synthetic "
                '(e.g. preset = "paper-a" with tasks = [10, 15])'
            )
        return data

    def kind(self) -> type[PresetBlock] | type[FilesBlock] | type[SyntheticBlock]:
        """The model of this block's kind, which then validates it whole."""
        data = self.model_extra or {}
        if "preset" in data:
            return PresetBlock
        return FilesBlock if "files" in data else SyntheticBlock


class AlgorithmBlock(_Block):
    """One ``[[algorithms]]`` table: a registry solver, its variants, params and grid."""

    solver: str
    name: str | None = None
    variants: OneOrMany = Field(default_factory=lambda: ["EA"])
    params: dict[str, Any] = Field(default_factory=dict)
    grid: dict[str, Any] = Field(default_factory=dict)
    runs: Count | None = None
    time_limit: Seconds = None
    work: Work = None


class ChainBlock(_Block):
    """One ``[[reference.chain]]`` table (:class:`ChainStep`)."""

    solver: str
    time_limit: Seconds = 10.0
    params: dict[str, Any] = Field(default_factory=dict)
    max_tasks: Count | None = None
    name: str | None = None
    energy: Literal["aware", "unaware"] | None = None
    work: Work = None


class ReferenceBlock(_Block):
    """The ``[reference]`` table (:class:`ReferencePolicy`)."""

    solver: str = "none"
    time_limit: Seconds = 10.0
    params: dict[str, Any] = Field(default_factory=dict)
    workers: Count = 1
    warm_start: bool = True
    known: str | None = None
    chain: list[ChainBlock] = Field(default_factory=list)
    bounds: bool = False
    bounds_time_limit: Seconds = 10.0
    work: Work = None
    bounds_work: Work = None


class ReportBlock(_Block):
    paper_reference: str = "ga"


class BenchFile(_Block):
    """A benchmark TOML file as written (the module docstring shows one)."""

    name: str | None = None
    description: str = ""
    seed: Seed = 0
    runs: Count = 1
    time_limit: Seconds = None
    work: Work = None
    reference: ReferenceBlock = Field(default_factory=ReferenceBlock)
    instances: list[InstanceBlock] = Field(min_length=1)
    algorithms: list[AlgorithmBlock] = Field(min_length=1)
    report: ReportBlock = Field(default_factory=ReportBlock)


# ----------------------------------------------------------------------------- loading
def load_config(path: str | Path) -> BenchConfig:
    """Read and validate a benchmark TOML file."""
    data, text = read_toml(path)
    p = Path(path)
    return parse_config(data, file=str(p), base=p.parent, text=text)


def parse_config(
    data: dict[str, Any], *, file: str | None = None, base: Path | None = None, text: str = ""
) -> BenchConfig:
    """Validate a config given as a dict (the parsed TOML) and expand its grid."""
    raw = validate_config(data, BenchFile, file)
    name = raw.name if raw.name is not None else (Path(file).stem if file else "bench")
    _plain_name(name, file)
    where = base or Path(".")
    instances = _instances(raw.instances, file, where)
    algorithms = _algorithms(raw.algorithms, file, raw.runs, raw.time_limit, raw.work)
    return BenchConfig(
        name=name,
        description=raw.description,
        seed=raw.seed,
        instances=instances,
        algorithms=algorithms,
        reference=_reference(raw.reference, file, where),
        paper_reference=raw.report.paper_reference,
        source=file,
        text=text,
    )


def _plain_name(name: str, file: str | None) -> None:
    """The config name becomes the folder ``results/<name>/``: no path separators, no ``..``."""
    from easdst.errors import EasdstError
    from easdst.files import check_name

    try:
        check_name(name, "name", ConfigError)
    except EasdstError as exc:
        raise ConfigError(exc.detail, file=file, field="name", fix=exc.fix) from None


def _checked_solver(
    solver: str, params: dict[str, Any], file: str | None, where: str, fix: str | None = None
) -> None:
    """Solver name, back end and params through the registry's checks (one place)."""
    from easdst.errors import SolverError
    from easdst.solvers import check_solver

    _solver_name(solver, file, f"{where}.solver", fix)
    try:
        check_solver(solver, params)
    except SolverError as exc:
        field = str(exc.field or "")
        inner = "solver" if field.startswith("--solver") else field
        raise ConfigError(exc.detail, file=file, field=f"{where}.{inner}", fix=exc.fix) from None


def _checked_knobs(block: PresetBlock, file: str | None, where: str, sizes: dict) -> None:
    """A preset block's sizes and knobs through the generator's own checks, at load time."""
    from easdst.generate import GeneratorError, check_request

    try:
        check_request(block.preset, knobs=block.knobs, **sizes)
    except GeneratorError as exc:
        field = str(exc.field or "")
        inner = (
            field
            if field in ("preset", "robots", "tasks", "orders", "seed")
            else (f"knobs.{field}" if field != "knobs" else "knobs")
        )
        raise ConfigError(exc.detail, file=file, field=f"{where}.{inner}", fix=exc.fix) from None


def _instances(
    blocks: list[InstanceBlock], file: str | None, base: Path
) -> tuple[InstanceSpec, ...]:
    out: list[InstanceSpec] = []
    for i, raw in enumerate(blocks):
        where = f"instances[{i}]"
        block = validate_config(raw.model_extra or {}, raw.kind(), file, prefix=where)
        if isinstance(block, PresetBlock):
            out.extend(_preset_instances(block, file, where))
        elif isinstance(block, FilesBlock):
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


def _preset_instances(block: PresetBlock, file: str | None, where: str) -> list[InstanceSpec]:
    label = block.label or block.preset
    out = []
    grid = itertools.product(
        _listify(block.robots), _listify(block.tasks), _listify(block.orders), _listify(block.seeds)
    )
    for robots, tasks, orders, seed in grid:
        for key, value in (("robots", robots), ("tasks", tasks), ("orders", orders)):
            if value is not None:
                _int(value, file, f"{where}.{key}", minimum=1)
        _int(seed, file, f"{where}.seeds", minimum=0)
        _checked_knobs(
            block, file, where, {"robots": robots, "tasks": tasks, "orders": orders, "seed": seed}
        )
        parts = [label]
        parts += [f"n{robots}"] if robots is not None else []
        parts += [f"m{tasks}"] if tasks is not None else []
        parts += [f"o{orders}"] if orders is not None else []
        parts.append(f"s{seed}")
        options = {
            "preset": block.preset,
            "robots": robots,
            "tasks": tasks,
            "orders": orders,
            "seed": seed,
            **block.knobs,
        }
        out.append(InstanceSpec("-".join(parts), "preset", options))
    return out


def _file_instances(
    block: FilesBlock, file: str | None, where: str, base: Path
) -> list[InstanceSpec]:
    out = []
    for pattern in _listify(block.files):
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


def _synthetic_instances(block: SyntheticBlock, file: str | None, where: str) -> list[InstanceSpec]:
    label = block.label or "synthetic"
    out = []
    for seed in _listify(block.seeds):
        _int(seed, file, f"{where}.seeds", minimum=0)
        r, t = block.synthetic.get("robots", 2), block.synthetic.get("tasks", 5)
        out.append(
            InstanceSpec(
                f"{label}-n{r}-m{t}-s{seed}", "synthetic", {**block.synthetic, "seed": seed}
            )
        )
    return out


def _solver_name(solver: str, file: str | None, where: str, fix: str | None = None) -> str:
    from easdst.solvers import SOLVERS, split_name

    if split_name(solver)[0] not in SOLVERS:
        raise ConfigError(
            f"unknown solver {solver!r}",
            file=file,
            field=where,
            fix=fix or "use one of " + ", ".join(SOLVERS),
        )
    return solver


def _algorithms(
    blocks: list[AlgorithmBlock],
    file: str | None,
    runs: int,
    time_limit: float | None,
    work: float | None = None,
) -> tuple[AlgorithmSpec, ...]:
    from easdst.solvers import split_name

    out: list[AlgorithmSpec] = []
    for i, block in enumerate(blocks):
        where = f"algorithms[{i}]"
        solver = _solver_name(block.solver, file, f"{where}.solver")
        name = block.name or split_name(solver)[0].upper()
        variants = tuple(
            parse_variant(v, file=file, where=f"{where}.variants") for v in _listify(block.variants)
        )
        alg_runs = block.runs if block.runs is not None else runs
        limit = block.time_limit if "time_limit" in block.model_fields_set else time_limit
        budget = block.work if "work" in block.model_fields_set else work
        keys = sorted(block.grid)
        for k in keys:
            if _listify(block.grid[k]) == []:
                raise ConfigError(
                    "an empty list of values runs nothing",
                    file=file,
                    field=f"{where}.grid.{k}",
                    fix="give at least one value, or drop the key",
                )
        for combo in itertools.product(*(_listify(block.grid[k]) for k in keys)):
            setting = ",".join(f"{k}={v}" for k, v in zip(keys, combo, strict=True))
            merged = {**block.params, **dict(zip(keys, combo, strict=True))}
            _checked_solver(solver, merged, file, where)
            out.append(
                AlgorithmSpec(name, solver, setting, merged, variants, alg_runs, limit, budget)
            )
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


def _reference(block: ReferenceBlock, file: str | None, base: Path) -> ReferencePolicy:
    if block.solver.lower() != "none":
        if block.chain:
            raise ConfigError(
                "give either a single solver or a chain, not both",
                file=file,
                field="reference.solver",
                fix="drop `solver` (and its time_limit/params) or the [[reference.chain]] tables",
            )
        _checked_solver(
            block.solver, dict(block.params), file, "reference", fix='use "cpsat", "milp" or "none"'
        )
    return ReferencePolicy(
        solver=block.solver,
        time_limit=_wall(block, "time_limit", block.work),
        params=dict(block.params),
        workers=block.workers,
        warm_start=block.warm_start,
        known=_known_path(block.known, file, base),
        chain=_chain(block.chain, file),
        bounds=block.bounds,
        bounds_time_limit=_wall(block, "bounds_time_limit", block.bounds_work),
        work=block.work,
        bounds_work=block.bounds_work,
    )


def _wall(block: _Block, key: str, work: float | None) -> float | None:
    """A block's wall limit: as written; when not written, its default unless a work budget
    is given (a work budget alone is deterministic: SPEC 13, no default wall cap added)."""
    if key in block.model_fields_set or work is None:
        return getattr(block, key)
    return None


def _chain(blocks: list[ChainBlock], file: str | None) -> tuple[ChainStep, ...]:
    """The ``[[reference.chain]]`` solvers, each checked by the registry; no solver twice (its
    name is the source's key in the store)."""
    out: list[ChainStep] = []
    for i, block in enumerate(blocks):
        where = f"reference.chain[{i}]"
        _checked_solver(block.solver, dict(block.params), file, where)
        step = ChainStep(
            block.solver,
            _wall(block, "time_limit", block.work),
            dict(block.params),
            block.max_tasks,
            block.name,
            block.energy,
            block.work,
        )
        if step.key in [s.key for s in out]:
            raise ConfigError(
                f"source {step.key!r} appears twice in the chain",
                file=file,
                field=f"{where}.name" if block.name else f"{where}.solver",
                fix='give the second one its own name = "..." (or list the solver once)',
            )
        out.append(step)
    return tuple(out)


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


def _int(value: Any, file: str | None, where: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"must be an integer >= {minimum}, got {value!r}", file=file, field=where)
    return int(value)
