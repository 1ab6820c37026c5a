"""Decoder speed: ns per task per particle, reference (Python) against batch (Numba).

Run ``python -m benchmarks.decoder``. For S in {100, 1000} particles and M in {10, 50, 80}
tasks on a paper-a instance (6 robots, one charger of capacity 2; H1's generator) -- or a
synthetic one when ``--synthetic`` is given or the generator is missing -- both decoders
evaluate the same random population in the same run; the table gives ns per task per particle
and their ratio. Target (issue 3): batch <= 50 ns at S = 1000, M = 80, and >= 30x the
reference. The batch figure is the best of ``--repeat`` calls after one warm-up call (JIT).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from easdst.compiled import CompiledInstance, synthetic  # noqa: E402
from easdst.decoder.batch import evaluate  # noqa: E402
from easdst.decoder.plain import decode  # noqa: E402


def instance(tasks: int, use_synthetic: bool) -> CompiledInstance:
    """A paper-a instance with ``tasks`` tasks (or a synthetic one with 6 robots)."""
    if not use_synthetic:
        try:
            from easdst.compile import compile_instance
            from easdst.generate import generate

            return compile_instance(generate("paper-a", tasks=tasks, seed=0))
        except ImportError:
            pass
    return synthetic(0, robots=6, tasks=tasks, orders=max(1, tasks // 10), capacity=2, battery=0.3)


def measure(
    compiled: CompiledInstance, size: int, repeat: int, seed: int = 0
) -> tuple[float, float, float]:
    """(reference ns, batch ns, share of feasible particles) per task per particle."""
    rng = np.random.default_rng(seed)
    pop = rng.integers(0, compiled.n_robots, size=(size, compiled.n_tasks))
    work = size * compiled.n_tasks
    evaluate(compiled, pop[:2])  # compile / load the JIT cache
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        ev = evaluate(compiled, pop)
        best = min(best, time.perf_counter() - t0)
    t0 = time.perf_counter()
    for s in range(size):
        decode(compiled, pop[s])
    ref = time.perf_counter() - t0
    return ref / work * 1e9, best / work * 1e9, float(ev.feasible.mean())


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--synthetic", action="store_true", help="use synthetic instances")
    parser.add_argument("--repeat", type=int, default=5, help="batch calls per point (best kept)")
    args = parser.parse_args(argv)
    print(f"{'S':>5} {'M':>3} {'reference ns':>13} {'batch ns':>9} {'ratio':>7} {'feasible':>8}")
    for size in (100, 1000):
        for tasks in (10, 50, 80):
            compiled = instance(tasks, args.synthetic)
            ref, batch, feasible = measure(compiled, size, args.repeat)
            print(
                f"{size:>5} {tasks:>3} {ref:>13.0f} {batch:>9.1f} {ref / batch:>7.0f} {feasible:>8.2f}"
            )


if __name__ == "__main__":
    main()
