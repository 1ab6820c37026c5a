"""The report's study section: per-size intervals and the study figures (issue 15).

:func:`sections` is what :func:`easdst.bench.report._sections` adds (one line there); it joins
:mod:`easdst.bench.study_tables` and :mod:`easdst.bench.study_figures` so neither imports the
other's caller. Nothing is added for a store with one instance per size (see
:mod:`easdst.bench.study_tables`), so such stores report exactly what they did before.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pandas as pd

from easdst.bench import study_figures
from easdst.bench.study_tables import (
    display_table,
    instance_values,
    per_size_table,
    several_instances_per_size,
)


def seeded_instances(meta: dict[str, str] | None) -> set[str] | None:
    """Ids of the config's instances made from a generator seed (``preset`` or ``synthetic``);
    None when the store carries no config (every instance then counts)."""
    import json

    try:
        config = json.loads((meta or {}).get("config_normalised", ""))
    except ValueError:
        return None
    return {i["id"] for i in config.get("instances", []) if i.get("kind") != "file"}


def sections(
    runs: pd.DataFrame,
    out: Path,
    save: Callable[[pd.DataFrame, str, Path], None],
    figures_too: bool = True,
    meta: dict[str, str] | None = None,
) -> list[tuple[str, str, Any]]:
    """The report's per-size section and the study figures: only for a store with several
    generator seeds per size (instance files, e.g. ``instances/small/``, are not seeds of a
    family; see :mod:`easdst.bench.study_tables`)."""
    values = instance_values(runs)
    seeded = seeded_instances(meta)
    family = values if seeded is None else values[values["instance"].isin(seeded)]
    if not several_instances_per_size(family):
        return []
    table = per_size_table(values)
    save(table, "per-size-intervals", out)
    secs: list[tuple[str, str, Any]] = [
        (
            "Mean over instances per size, with 95 % bootstrap intervals",
            "Each cell: mean over the instances (generator seeds) of the size, then the 95 % "
            "percentile bootstrap interval (B = 10,000, seeded). ORE/ARE/WRE in % against the "
            "reference (proven optimum, else best known); gap_best / gap_mean: certified gap "
            "(%) of the best / average run to the reference's best bound. instances: with a "
            "feasible run; proven_refs: instances whose reference is a proven optimum.",
            display_table(table),
        )
    ]
    if figures_too:
        figs = out / "figures"
        for title, path in (
            ("Certified gap against size (95 % bands)", study_figures.certified_gap(values, figs)),
            ("Anytime curves at equal time", study_figures.anytime(runs, figs)),
            (
                "EA versus EU executed makespan (95 % bands)",
                study_figures.ea_versus_eu(values, figs),
            ),
        ):
            if path is not None:
                secs.append((title, "", path))
    return secs
