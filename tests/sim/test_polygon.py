"""sim.polygon.polygon_is_simple (the sweep) agrees with the all-pairs definition."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from sim.polygon import (
    ALL_PAIRS_MAX_VERTICES,
    _has_area_and_distinct_vertices,
    _sweep_finds_no_touch,
    polygon_is_simple,
    segments_touch,
)


def all_pairs_is_simple(points) -> bool:
    """The definition, checked the slow way: area > 0, no repeated vertex, no two non-adjacent
    edges touching."""
    n = len(points)
    if n < 3 or len(set(points)) < n:
        return False
    area2 = sum(points[i][0] * points[(i + 1) % n][1] - points[(i + 1) % n][0] * points[i][1]
                for i in range(n))
    if abs(area2) <= 1e-12:
        return False
    for i in range(n):
        for j in range(i + 2, n):
            if (j + 1) % n == i:
                continue
            if segments_touch(points[i], points[(i + 1) % n], points[j], points[(j + 1) % n]):
                return False
    return True


# small integer lattices: collinear edges, touching vertices and T-junctions are common
lattice_polygons_max_size = 14
lattice_polygons = st.integers(1, 6).flatmap(lambda g: st.lists(
    st.tuples(st.integers(0, g).map(float), st.integers(0, g).map(float)),
    min_size=3, max_size=lattice_polygons_max_size))


@settings(max_examples=300, deadline=None)
@given(points=lattice_polygons)
def test_the_sweep_agrees_with_all_pairs_on_degenerate_lattices(points):
    expected = all_pairs_is_simple(points)
    assert polygon_is_simple(points) == expected
    # polygon_is_simple tests a small polygon pair by pair: the sweep, checked on its own
    # on the small ones too
    if _has_area_and_distinct_vertices(points):
        assert _sweep_finds_no_touch(points) == expected


def test_both_paths_are_taken():
    """The lattices above reach past ALL_PAIRS_MAX_VERTICES, so polygon_is_simple's sweep
    is compared with the definition as well as its pair tests."""
    assert 3 <= ALL_PAIRS_MAX_VERTICES < lattice_polygons_max_size


def test_hand_cases():
    square = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
    assert polygon_is_simple(square) and polygon_is_simple(square[::-1])
    assert not polygon_is_simple([(0, 0), (1, 1), (0, 1), (1, 0)])  # bow tie
    assert polygon_is_simple([(0, 0), (1, 0), (2, 0), (2, 1)])  # a straight-through vertex
    assert not polygon_is_simple([(0, 0), (2, 0), (1, 0), (1, 1)])  # an edge folds back
    assert not polygon_is_simple([(0, 0), (2, 0), (2, 2), (1, 0), (0, 2)])  # vertex on an edge
    assert not polygon_is_simple([(0, 0), (1, 0), (2, 0)])  # no area
