"""Generated text names paths relative to the repository, never the machine's."""

from __future__ import annotations

import csv

from evaluation.context import BARN_INDEX, REPO, repo_relative
from evaluation.report import save_rows


def test_the_default_barn_index_is_found_beside_the_checkout():
    assert BARN_INDEX == REPO.parent / "shared" / "maps" / "barn" / "index.json"
    assert repo_relative(BARN_INDEX) == "../shared/maps/barn/index.json"


def test_saved_rows_name_their_source_relative_to_the_repository(tmp_path):
    rows = [{"source": str(REPO / "resources" / "scenarios" / "default.json"), "seed": 0},
            {"source": str(REPO.parent / "shared" / "maps" / "barn" / "index.json"), "seed": 1},
            {"source": "resources/scenarios/corridor.json", "seed": 2}]
    path = save_rows(tmp_path, "runs", rows)
    with path.open() as fh:
        sources = [r["source"] for r in csv.DictReader(fh)]
    assert sources == ["resources/scenarios/default.json", "../shared/maps/barn/index.json",
                       "resources/scenarios/corridor.json"]
