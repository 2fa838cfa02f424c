"""Statistics over the Monte Carlo seeds: quantile columns, the Wilson interval, and per-seed views of the tables.

Every seed's measures are rows of ``results/tables/monte_carlo.csv`` (``study``, ``seed``, the keys of its
table, the measures).  :func:`with_statistics` adds ``<measure>_median``, ``_p05`` and ``_p95`` to a nominal table;
:class:`SeedTables` rebuilds, for one seed, every table the seeds repeat (:data:`SEEDED_TABLES`), so that a
claim can be checked seed by seed; :func:`wilson_interval` and :func:`share_verdict` turn "holds in k of N"
into a verdict (``docs/monte_carlo.md``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import pandas as pd
from scipy import stats

__all__ = [
    "QUANTILES",
    "SEEDED_TABLES",
    "SeedTables",
    "share_verdict",
    "statistics_columns",
    "wilson_interval",
    "with_statistics",
]

QUANTILES: dict[str, float] = {"median": 0.5, "p05": 0.05, "p95": 0.95}

# table -> (study, condition, controller) : the rows of monte_carlo.csv a table's seed view is built from (None:
# every condition / controller), and the key columns that identify a row of the table.
SEEDED_TABLES: dict[str, tuple[str, str | None, str | None, tuple[str, ...]]] = {
    "table2.csv": ("table2", None, None, ("signal", "controller")),
    "five_frequency.csv": ("five_frequency", None, None, ("frequency_Hz", "controller")),
    "table3.csv": ("seat", "room", "cascade", ("road",)),
    "table4.csv": ("seat", "room", "olc_im", ("road",)),
    "table5.csv": ("seat", "hot", "cascade", ("road",)),
    "table6.csv": ("seat", "hot", "olc_im", ("road",)),
    "ride_comfort.csv": ("seat", None, None, ("condition", "road", "controller")),
    "temperature_sweep.csv": ("temperature_sweep", None, None, ("temperature_C", "controller")),
}


def _select(mc: pd.DataFrame, table: str, roads: Sequence[str] | None = None) -> pd.DataFrame:
    study, condition, controller, _ = SEEDED_TABLES[table]
    sel = mc["study"] == study
    if condition is not None:
        sel &= (mc["condition"] == condition) & (mc["controller"] == controller)
        if roads is not None:
            sel &= mc["road"].isin(list(roads))
    return mc[sel]


def with_statistics(nominal: pd.DataFrame, mc: pd.DataFrame, table: str, measures: Sequence[str],
                    roads: Sequence[str] | None = None) -> pd.DataFrame:  # fmt: skip
    """``nominal`` (one row per key of ``table``) with the columns ``<m>_median``, ``<m>_p05`` and ``<m>_p95`` of
    every measure ``m`` over the seeds' rows of ``mc`` with the same key (NaN for a key no seed has)."""
    keys = list(SEEDED_TABLES[table][3])
    rows = _select(mc, table, roads)
    q = rows.groupby(keys, sort=False)[list(measures)]
    parts = [q.quantile(p).rename(columns=lambda m, n=name: f"{m}_{n}") for name, p in QUANTILES.items()]
    ordered = [f"{m}_{n}" for m in measures for n in QUANTILES]
    summary = pd.concat(parts, axis=1)[ordered].reset_index()
    return nominal.merge(summary, on=keys, how="left", validate="one_to_one")


@dataclass(frozen=True, eq=False)
class SeedTables:
    """Per-seed views of the seeded tables: the rows of one seed, in the columns of the nominal table.

    Parameters
    ----------
    mc : pandas.DataFrame
        ``monte_carlo.csv``.
    table_roads : sequence of str
        The roads of Tables 3-6.
    """

    mc: pd.DataFrame
    table_roads: tuple[str, ...]
    _views: dict = field(default_factory=dict, init=False, repr=False)  # seed -> its view, built once

    @property
    def seeds(self) -> list[int]:
        return sorted(int(s) for s in self.mc["seed"].unique())

    @property
    def tables(self) -> set[str]:
        """The tables with a view: those of :data:`SEEDED_TABLES` whose study has rows."""
        studies = set(self.mc["study"])
        return {name for name, spec in SEEDED_TABLES.items() if spec[0] in studies}

    def view(self, seed: int) -> dict[str, pd.DataFrame]:
        """Every seeded table as seed ``seed`` gives it (built on the first call, then reused)."""
        if seed not in self._views:
            self._views[seed] = self._build_view(seed)
        return self._views[seed]

    def _build_view(self, seed: int) -> dict[str, pd.DataFrame]:
        one = self.mc[self.mc["seed"] == seed]
        out = {}
        for name in self.tables:
            rows = _select(one, name, self.table_roads if name.startswith("table") else None)
            out[name] = rows.dropna(axis=1, how="all").reset_index(drop=True)
        return out


def wilson_interval(k: int, n: int, confidence: float) -> tuple[float, float]:
    """The Wilson score interval of a share ``k / n`` at ``confidence`` (two-sided) [-]."""
    if n <= 0 or not 0 <= k <= n:
        raise ValueError(f"need 0 <= k <= n and n > 0, got k = {k}, n = {n}")
    z = float(stats.norm.ppf(0.5 + confidence / 2))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)  # exact at the ends, not a rounding error away
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


def share_verdict(k: int, n: int, confidence: float) -> tuple[str, float, float]:
    """``holds`` when the interval of the share of seeds lies above one half, ``does not hold`` below it,
    ``undecided`` when it straddles one half; with the interval."""
    lo, hi = wilson_interval(k, n, confidence)
    verdict = "holds" if lo > 0.5 else "does not hold" if hi < 0.5 else "undecided"
    return verdict, lo, hi


def statistics_columns(measures: Sequence[str]) -> list[str]:
    """The columns :func:`with_statistics` adds, in order."""
    return [f"{m}_{n}" for m in measures for n in QUANTILES]
