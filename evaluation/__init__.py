"""FusionNav evaluation: reproduce the paper's claims, compare methods on BARN, publish.

`python -m evaluation --out docs` runs every claim (evaluation.claims) and the BARN comparison
(evaluation.barn) through sim.batch's executors, writes PNG figures (evaluation.figures) and
markdown tables (evaluation.tables) into docs/results.md between generated-section markers.
This package sits above sim like the app does, so it may import Qt (pyqtgraph) for the figures.
"""
