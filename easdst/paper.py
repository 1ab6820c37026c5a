"""Numbers the source study publishes, for side-by-side comparison with ours.

Tables 2 and 3 of the source (Scenario A, EA, relative errors in % with GA's best as the
reference; S = 100 and S = 1000). Table 3 as printed stops at M = 75. Rows: M -> the nine
values GA ORE/ARE/WRE, PSO ORE/ARE/WRE, APSO ORE/ARE/WRE. Transcribed from
``shared/seed/000_ad2f9027c7d5e6d6.txt``.
"""

from __future__ import annotations

COLUMNS = (
    "GA ORE",
    "GA ARE",
    "GA WRE",
    "PSO ORE",
    "PSO ARE",
    "PSO WRE",
    "APSO ORE",
    "APSO ARE",
    "APSO WRE",
)

TABLE_2_S100: dict[int, tuple[float, ...]] = {
    10: (0.0, 1.1, 4.0, 2.8, 17.8, 31.6, 1.9, 29.6, 33.0),
    15: (0.0, 11.5, 18.7, 22.4, 24.8, 28.4, 13.6, 17.9, 31.8),
    20: (0.0, 0.3, 1.9, 8.9, 13.8, 21.3, 4.5, 13.1, 18.4),
    25: (0.0, 0.6, 2.1, 10.0, 17.7, 24.7, 8.4, 14.6, 21.5),
    30: (0.0, 4.9, 8.1, 11.1, 13.2, 19.5, 10.6, 13.2, 21.3),
    35: (0.0, 3.7, 6.1, 8.2, 11.1, 13.0, 5.6, 10.7, 16.5),
    40: (0.0, 3.7, 6.9, 6.1, 10.9, 13.1, 6.8, 9.6, 14.2),
    45: (0.0, 2.9, 6.7, 4.0, 8.1, 15.9, 7.1, 10.1, 14.1),
    50: (0.0, 2.3, 3.4, 7.2, 12.5, 15.1, 6.7, 9.3, 12.7),
    55: (0.0, 2.3, 3.6, 6.0, 9.5, 13.6, 10.2, 10.8, 13.6),
    60: (0.0, 3.4, 4.4, 8.9, 12.2, 16.5, 5.2, 8.7, 16.6),
    65: (0.0, 4.8, 6.9, 7.3, 11.9, 14.5, 8.8, 13.8, 15.5),
    70: (0.0, 2.3, 3.6, 5.4, 8.3, 11.5, 3.9, 9.5, 11.8),
    75: (0.0, 1.0, 1.9, 3.5, 6.4, 12.1, 1.1, 3.3, 5.8),
    80: (0.0, 0.7, 2.1, 4.4, 5.7, 8.5, 1.5, 4.7, 8.8),
}

TABLE_3_S1000: dict[int, tuple[float, ...]] = {
    10: (0.0, 1.1, 2.9, 1.8, 9.2, 12.9, 6.2, 8.1, 12.9),
    15: (0.0, 2.3, 5.8, 10.7, 15.8, 20.5, 8.7, 12.2, 19.3),
    20: (0.0, 3.1, 8.4, 14.5, 16.1, 19.6, 11.4, 12.7, 14.4),
    25: (0.0, 0.9, 3.3, 8.1, 10.3, 10.8, 4.1, 6.7, 14.9),
    30: (0.0, 0.8, 1.8, 0.7, 4.0, 12.2, 3.6, 8.9, 11.7),
    35: (0.0, 2.1, 5.3, 8.5, 9.8, 11.8, 7.1, 9.5, 12.2),
    40: (0.0, 1.3, 3.1, 3.9, 6.5, 9.5, 5.8, 8.1, 11.2),
    45: (0.0, 0.4, 1.2, 5.7, 8.0, 10.1, 4.6, 5.6, 6.9),
    50: (0.0, 5.5, 6.9, 5.5, 10.1, 12.3, 7.8, 9.8, 13.4),
    55: (0.0, 2.9, 4.4, 5.0, 6.5, 8.3, 0.9, 4.1, 8.1),
    60: (0.0, 0.7, 1.1, 4.7, 7.5, 8.8, 4.6, 6.7, 8.2),
    65: (0.0, 0.9, 1.5, 4.1, 5.7, 6.9, 3.5, 4.4, 5.0),
    70: (0.0, 1.3, 1.9, 4.9, 6.6, 7.6, 0.7, 2.4, 3.0),
    75: (0.0, 1.1, 2.1, 0.7, 4.7, 7.9, 3.2, 6.7, 8.0),
}

CLAIMS = {
    "ea_gain": "EA completes about 15 % sooner than EU (executed schedules, Fig 14 and 17)",
    "ga_best": "GA gives the best optimisation results (Fig 15-16, Tables 2-3)",
    "apso_fastest": "APSO is much faster than GA, particularly at large scale (Fig 15-16)",
    "kpi": "successful collaborative task execution > 99 % over 1,000 trials (KPI > 95 %)",
}


def source_table(population: int):
    """The source's Table 2 (S = 100) or Table 3 (S = 1000) as a pandas DataFrame (index M)."""
    import pandas as pd

    table = {100: TABLE_2_S100, 1000: TABLE_3_S1000}[population]
    return pd.DataFrame.from_dict(table, orient="index", columns=list(COLUMNS)).rename_axis("M")
