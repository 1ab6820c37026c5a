"""The batch benchmark (SPEC sections 7-8): configs, results store, runner, references, report.

``easdst bench CONFIG`` expands a TOML config (:mod:`.config`) into runs, computes each
instance's reference first (:mod:`.reference`), runs every run as an independent task
(:mod:`.executor`: in-process or Dask) and writes one SQLite row per finished run
(:mod:`.store`). ``easdst report STORE`` turns a store into ORE/ARE/WRE tables, figures and a
solver comparison (:mod:`.metrics`, :mod:`.report`, :mod:`.figures`).
"""

from easdst.bench.config import BenchConfig, load_config, parse_config
from easdst.bench.runner import BenchSummary, run_benchmark
from easdst.bench.store import ResultStore

__all__ = [
    "BenchConfig",
    "BenchSummary",
    "ResultStore",
    "load_config",
    "parse_config",
    "run_benchmark",
]
