"""Markdown tables, number formatting and generated sections of docs/results.md.

A generated section sits between `<!-- BEGIN generated:NAME -->` and `<!-- END generated:NAME -->`
so the hand-written analysis around it survives reruns (`replace_section`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence


class TableError(ValueError):
    """A table cannot be built as asked (ragged rows, no columns)."""


def fmt(value, digits: int = 2) -> str:
    """A cell: None/NaN -> "-", inf -> "inf", bool -> yes/no, floats with `digits` decimals."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "-"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.{digits}f}"
    return str(value).replace("|", "\\|")


def pct(fraction: float, digits: int = 0) -> str:
    """0.875 -> "87.5 %" (digits=1); NaN -> "-"."""
    if fraction is None or not math.isfinite(fraction):
        return "-"
    return f"{100.0 * fraction:.{digits}f} %"


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence], digits: int = 2,
                   align: str | None = None) -> str:
    """A GitHub markdown table. rows: sequences of cells (formatted by `fmt`).

    align: one letter per column, "l" or "r" (default: first column left, the rest right).
    """
    n = len(headers)
    if n == 0:
        raise TableError("headers: need at least one column")
    for i, row in enumerate(rows):
        if len(row) != n:
            raise TableError(f"rows[{i}]: has {len(row)} cells, expected {n}")
    align = align if align is not None else "l" + "r" * (n - 1)
    if len(align) != n or set(align) - {"l", "r"}:
        raise TableError(f"align: need {n} letters of 'l'/'r', got {align!r}")
    rule = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(str(h) for h in headers) + " |",
             "| " + " | ".join(rule) + " |"]
    for row in rows:
        lines.append("| " + " | ".join(fmt(c, digits) for c in row) + " |")
    return "\n".join(lines)


def _markers(name: str) -> tuple[str, str]:
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise TableError(f"name: section names are letters, digits, '_', '.', '-', got {name!r}")
    return f"<!-- BEGIN generated:{name} -->", f"<!-- END generated:{name} -->"


def replace_section(text: str, name: str, content: str) -> str:
    """`text` with section `name` replaced by `content` (appended at the end if absent)."""
    begin, end = _markers(name)
    block = f"{begin}\n{content.strip()}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.DOTALL)
    if pattern.search(text):
        return pattern.sub(lambda _m: block, text, count=1)
    sep = "" if not text or text.endswith("\n\n") else ("\n" if text.endswith("\n") else "\n\n")
    return f"{text}{sep}{block}\n"


def read_section(text: str, name: str) -> str | None:
    """The content of section `name`, or None if the text has no such section."""
    begin, end = _markers(name)
    m = re.search(re.escape(begin) + r"\n?(.*?)\n?" + re.escape(end), text, re.DOTALL)
    return m.group(1) if m else None
