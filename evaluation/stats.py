"""Aggregation of batch rows: groups, finite means, spreads and percentiles."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence


def group_by(rows: Iterable[dict], *keys: str) -> dict[tuple, list[dict]]:
    """Rows grouped by the values of `keys`, groups in first-seen order."""
    out: dict[tuple, list[dict]] = {}
    for row in rows:
        out.setdefault(tuple(row[k] for k in keys), []).append(row)
    return out


def finite(values: Iterable) -> list[float]:
    """The finite numbers among values (numbers or CSV strings; blanks and text skipped)."""
    out = []
    for v in values:
        try:
            x = float(v)
        except (TypeError, ValueError):
            continue
        if math.isfinite(x):
            out.append(x)
    return out


def mean(values: Iterable) -> float:
    """Mean of the finite values (NaN if none)."""
    vals = finite(values)
    return sum(vals) / len(vals) if vals else math.nan


def std(values: Iterable) -> float:
    """Sample standard deviation of the finite values (NaN for fewer than 2)."""
    vals = finite(values)
    if len(vals) < 2:
        return math.nan
    m = sum(vals) / len(vals)
    return math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1))


def minimum(values: Iterable) -> float:
    vals = finite(values)
    return min(vals) if vals else math.nan


def rate(rows: Sequence[dict], predicate: Callable[[dict], bool]) -> float:
    """Fraction of rows satisfying predicate (NaN for no rows)."""
    return sum(1 for r in rows if predicate(r)) / len(rows) if rows else math.nan


def truthy(value) -> bool:
    """A CSV cell or a Python value as a bool ("True"/"False", 1/0, True/False)."""
    if isinstance(value, str):
        return value.strip().lower() in ("true", "1", "yes")
    return bool(value)


def method_summary(rows: Sequence[dict]) -> dict:
    """Success rate, collisions, time/path (successful runs), clearance, BARN score of a group.

    Needs success, collisions and time_s per row; the other columns are optional (NaN if absent).
    """
    ok = [r for r in rows if truthy(r["success"])]
    return {
        "runs": len(rows),
        "success_rate": rate(rows, lambda r: truthy(r["success"])),
        "collision_rate": rate(rows, lambda r: float(r["collisions"]) > 0),
        "mean_collisions": mean(r["collisions"] for r in rows),
        "mean_time_s": mean(r["time_s"] for r in ok),
        "mean_path_length_m": mean(r.get("path_length_m") for r in ok),
        "mean_min_clearance_m": mean(r.get("min_clearance_m") for r in rows),
        "min_min_clearance_m": minimum(r.get("min_clearance_m") for r in rows),
        "mean_barn_score": mean(r.get("barn_score") for r in rows),
    }
