"""Is a polygon simple? A Shamos-Hoey sweep: O(n log n) comparisons instead of all edge pairs.

A polygon (closed, vertices in either orientation) is simple when its area is nonzero, no vertex
repeats and no two non-adjacent edges touch. The sweep visits the edges' endpoints from left to
right (ties: lower first, insertions before deletions) and keeps the edges that span the sweep
line ordered from bottom to top. Two edges that touch are neighbours in that order just before
the leftmost touching point, so only neighbours need the exact segment test: a new edge with its
two neighbours, and the two edges that become neighbours when one between them ends.
"""

from __future__ import annotations

from collections.abc import Sequence

Point = tuple[float, float]


def orient(a: Point, b: Point, c: Point) -> float:
    """> 0 when c is left of the directed line a->b, < 0 right of it, 0 on it."""
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_box(a: Point, b: Point, c: Point) -> bool:
    return (min(a[0], b[0]) <= c[0] <= max(a[0], b[0])
            and min(a[1], b[1]) <= c[1] <= max(a[1], b[1]))


def segments_touch(p1: Point, p2: Point, p3: Point, p4: Point) -> bool:
    """Do the closed segments p1p2 and p3p4 intersect (touching counts)?"""
    d1, d2 = orient(p3, p4, p1), orient(p3, p4, p2)
    d3, d4 = orient(p1, p2, p3), orient(p1, p2, p4)
    if (((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0))
            and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0))):
        return True
    return ((d1 == 0 and _on_box(p3, p4, p1)) or (d2 == 0 and _on_box(p3, p4, p2))
            or (d3 == 0 and _on_box(p1, p2, p3)) or (d4 == 0 and _on_box(p1, p2, p4)))


# Up to this many vertices all pairs of non-adjacent edges are tested (n (n - 3) / 2 pairs:
# 2 for a box) rather than swept: the sweep's sorting and bookkeeping cost a 4-vertex polygon
# ~5x the pair tests (a 100,000-obstacle scenario validates 33,000 boxes).
ALL_PAIRS_MAX_VERTICES = 8


def polygon_is_simple(points: Sequence[Point]) -> bool:
    """True when the closed polygon has area > 0, no repeated vertex and no two non-adjacent
    edges that touch. O(n log n) comparisons (plus list insertions); a small polygon is
    tested pair by pair."""
    pts = [(float(x), float(y)) for x, y in points]
    if not _has_area_and_distinct_vertices(pts):
        return False
    if len(pts) <= ALL_PAIRS_MAX_VERTICES:
        return _no_pair_touches(pts)
    return _sweep_finds_no_touch(pts)


def _has_area_and_distinct_vertices(pts: list[Point]) -> bool:
    n = len(pts)
    if n < 3 or len(set(pts)) < n:
        return False  # a repeated vertex: two edges touch there (or an edge has length 0)
    area2 = sum(pts[i][0] * pts[(i + 1) % n][1] - pts[(i + 1) % n][0] * pts[i][1]
                for i in range(n))
    return abs(area2) > 1e-12


def _no_pair_touches(pts: list[Point]) -> bool:
    """No two non-adjacent edges touch, each pair tested (the definition)."""
    n = len(pts)
    for i in range(n):
        a, b = pts[i], pts[(i + 1) % n]
        for j in range(i + 2, n if i > 0 else n - 1):  # edge n-1 is adjacent to edge 0
            if segments_touch(a, b, pts[j], pts[(j + 1) % n]):
                return False
    return True


def _sweep_finds_no_touch(pts: list[Point]) -> bool:
    """No two non-adjacent edges touch, by the Shamos-Hoey sweep (the module's docstring);
    pts has area and distinct vertices."""
    n = len(pts)
    # edge i joins vertex i and i+1; stored as (left, right) in (x, y) order
    edges = [(a, b) if a < b else (b, a) for a, b in zip(pts, pts[1:] + pts[:1], strict=True)]
    events = sorted([(e[0], 0, i) for i, e in enumerate(edges)]
                    + [(e[1], 1, i) for i, e in enumerate(edges)])

    def adjacent(i: int, j: int) -> bool:
        return (i - j) % n in (1, n - 1)

    def touch(i: int, j: int) -> bool:
        return not adjacent(i, j) and segments_touch(*edges[i], *edges[j])

    def side(s: int, t: int) -> int:
        """+1 / -1: edge s (starting at the sweep point) lies above / below active edge t;
        0: they touch in a way that makes the polygon not simple."""
        left, right = edges[s]
        tl, tr = edges[t]
        if tl[0] == tr[0]:  # a vertical t spans [tl.y, tr.y] on the sweep line
            if left[1] > tr[1]:
                return 1
            if left[1] < tl[1]:
                return -1
            if left == tr:
                return 1
            if left == tl:  # adjacent edges leaving t's lower end; vertical s would overlap t
                return 0 if right[0] == left[0] else -1
            return 0
        o = orient(tl, tr, left)
        if o != 0:
            return 1 if o > 0 else -1
        if left == tr:  # s continues where t ends
            return 1
        if left != tl:
            return 0  # s starts on t's inside
        o = orient(tl, tr, right)  # both start at the shared vertex: order by direction
        return (o > 0) - (o < 0)

    def position(active: list[int], i: int) -> int:
        """Index of edge i in `active`, found by bisection at its right end (the edges there
        are in order, none crossing); a scan only if that fails (a near-degenerate tie)."""
        point = edges[i][1]
        lo, hi = 0, len(active)
        while lo < hi:  # first edge not strictly below the point
            mid = (lo + hi) // 2
            tl, tr = edges[active[mid]]
            below = tr[1] < point[1] if tl[0] == tr[0] else orient(tl, tr, point) > 0
            if below:
                lo = mid + 1
            else:
                hi = mid
        for k in range(lo, min(lo + 4, len(active))):  # edges ending at the point tie with i
            if active[k] == i:
                return k
        return active.index(i)

    active: list[int] = []  # edges crossing the sweep line, bottom to top
    for _point, kind, i in events:
        if kind == 0:
            lo, hi = 0, len(active)
            while lo < hi:
                mid = (lo + hi) // 2
                where = side(i, active[mid])
                if where == 0:
                    return False
                if where > 0:
                    lo = mid + 1
                else:
                    hi = mid
            active.insert(lo, i)
            if lo > 0 and touch(i, active[lo - 1]):
                return False
            if lo + 1 < len(active) and touch(i, active[lo + 1]):
                return False
        else:
            k = position(active, i)
            del active[k]
            if 0 < k < len(active) and touch(active[k - 1], active[k]):
                return False
    return True
