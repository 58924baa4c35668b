"""Network panel: the 10-5-8 steering network as a diagram with this step's activations.

Nodes are coloured by activation (0 = dark, 1 = bright, viridis), edges by weight: blue for
positive, red for negative, wider and more opaque for larger |w|. The weights come from
`set_network(SteeringNetwork)`; by default the shipped network (`nav.neural.load_default()`) when
it loads. The output chosen this step is ringed and its Table 1 correction is written out.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QVBoxLayout, QWidget

from app.panels._common import (
    ChangeCache,
    ElidedLabel,
    LiveLabel,
    deg,
    method_uses,
    set_text_item,
    signed_deg_text,
)
from app.plot_items import LineSet, PixelMarkers, PixelText, cache_texts, paint_only_contents
from nav.params import NetworkParams

LAYER_SIZES = (10, 5, 8)
IDLE_NODE_RGB = (40, 40, 40)  # a node with no activation to show
LAYER_X = (0.0, 1.0, 2.0)
INPUT_LABELS = (*(f"S{i} {-78.75 + 22.5 * i:+.1f}°" for i in range(8)), "PIR R", "PIR L")
_NODE_SIZE = 28
_COLORMAP = pg.colormap.get("viridis")
_POSITIVE = (70, 140, 255)
_NEGATIVE = (235, 70, 70)


def node_positions(layer: int) -> np.ndarray:
    """(n, 2) diagram positions of a layer's nodes: top to bottom in index order."""
    n = LAYER_SIZES[layer]
    y = (n - 1) / 2.0 - np.arange(n, dtype=float)
    return np.column_stack([np.full(n, LAYER_X[layer]), y])


def activation_color(value: float) -> QColor:
    """Node fill for an activation, clipped to 0..1 (sigmoid units), in ACTIVATION_LEVELS
    steps (the colour of its brush in activation_brushes)."""
    level = activation_level(value)
    return _COLORMAP.map(np.array([level / (ACTIVATION_LEVELS - 1)]), mode="qcolor")[0]


ACTIVATION_LEVELS = 256  # node colours in steps of 1/255 (what a colour channel can show)


def activation_brushes() -> list[Any]:
    """One brush per activation level 0..ACTIVATION_LEVELS-1, made once per panel: a node's
    brush is looked up, not built, on every step."""
    values = np.arange(ACTIVATION_LEVELS) / (ACTIVATION_LEVELS - 1)
    return [pg.mkBrush(c) for c in _COLORMAP.map(values, mode="qcolor")]


def activation_level(value: float) -> int:
    """The brush index of an activation (clipped to 0..1; NaN shows as 0)."""
    v = float(np.clip(value, 0.0, 1.0)) if np.isfinite(value) else 0.0
    return int(round(v * (ACTIVATION_LEVELS - 1)))


class NetworkPanel(QWidget):
    """Diagram of the 10-5-8 network. Entry points: set_step(record), set_network(net), clear()."""

    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self._cache = ChangeCache()
        self._brushes = activation_brushes()
        self._corrections_deg = tuple(NetworkParams().output_corrections_deg)
        self.network: Any = None

        self.view = pg.PlotWidget(title="Steering network 10-5-8")
        self.view.setMenuEnabled(False)
        self.view.setMouseEnabled(x=False, y=False)
        self.view.hideAxis("left")
        self.view.hideAxis("bottom")
        self.view.setRange(xRange=(-0.75, 2.75), yRange=(-5.2, 5.2), padding=0.0)
        cache_texts(self.view)  # its title
        paint_only_contents(self.view)
        # the 90 weighted edges, static between networks: one item Qt keeps as a pixmap
        self.edges = LineSet()
        self.view.addItem(self.edges)
        # Nodes, ring and texts are drawn by Qt alone (app/plot_items.py): 41 TextItems and
        # 4 scatter plots ran Python on every paint of this view.
        self.layers = [PixelMarkers(self.view, _NODE_SIZE, pen=pg.mkPen((220, 220, 220), width=1),
                                 brush=pg.mkBrush(*IDLE_NODE_RGB), z=10) for _ in range(3)]
        for i, layer in enumerate(self.layers):
            layer.setData(pos=node_positions(i))
        self.choice_ring = PixelMarkers(self.view, _NODE_SIZE + 12, brush=None,
                                     pen=pg.mkPen((255, 255, 255), width=3), z=11)
        # Static names left of the inputs and right of the outputs; activation values beside.
        self.input_labels = self._texts(0, INPUT_LABELS, anchor=(1, 0.5), dx=-0.12)
        self.output_labels = self._texts(2, [signed_deg_text(c) for c in self._corrections_deg],
                                         anchor=(0, 0.5), dx=0.12)
        self.activation_texts = [
            self._texts(layer, [""] * LAYER_SIZES[layer], anchor=(0.5, 0.5), dx=0.0,
                        color=(255, 255, 255), size=6) for layer in range(3)]

        self.choice_label = LiveLabel("no step yet", lines=2, rich=True)
        self.weights_label = ElidedLabel("")  # long: cut, never widening the dock
        self.weights_label.setStyleSheet("color: gray;")
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.view, 1)
        layout.addWidget(self.choice_label)
        layout.addWidget(self.weights_label)
        self._load_default_network()
        self.clear()

    # ----- public API -------------------------------------------------------------------
    def set_network(self, network: Any, corrections_deg: tuple[float, ...] | None = None) -> None:
        """Draw the edges of `network` (SteeringNetwork: w_hidden (5,10), w_out (8,5))."""
        w_hidden = np.asarray(network.w_hidden, dtype=float)
        w_out = np.asarray(network.w_out, dtype=float)
        if w_hidden.shape != (5, 10) or w_out.shape != (8, 5):
            raise ValueError(f"network: expected w_hidden (5, 10) and w_out (8, 5), got "
                             f"{w_hidden.shape} and {w_out.shape}")
        self.network = network
        if corrections_deg is not None:
            self.set_corrections(corrections_deg)
        self._draw_edges(w_hidden, w_out)
        self.weights_label.setText(f"weights: max |w| hidden {np.abs(w_hidden).max():.2f}, "
                                   f"output {np.abs(w_out).max():.2f}; blue +, red −")

    def set_corrections(self, corrections_deg: tuple[float, ...]) -> None:
        """Table 1 corrections per output [deg] (NetworkParams.output_corrections_deg)."""
        values = tuple(float(c) for c in corrections_deg)
        if len(values) != 8:
            raise ValueError(f"corrections_deg: must list 8 values, got {len(values)}")
        self._corrections_deg = values
        for item, value in zip(self.output_labels, values, strict=True):
            item.setText(signed_deg_text(value))
        self._cache.clear()

    def set_scenario(self, scenario: Any) -> None:
        """Use `scenario.nav.network`'s Table 1 corrections (and its weights file if not default)."""
        network_params = scenario.nav.network
        self.set_corrections(network_params.output_corrections_deg)
        if network_params.weights_file != "default":
            self.load_weights(network_params.weights_file)

    def load_weights(self, path: str) -> None:
        """Show the network stored in a weights file (e.g. from TrainingPanel.sigWeightsReady)."""
        from nav.neural import SteeringNetwork

        try:
            network = SteeringNetwork.load(path)
        except ValueError as exc:  # WeightsError names the file and the field
            self.weights_label.setText(f"weights not loaded: {exc}")
            return
        self.set_network(network)

    def set_step(self, record: Any) -> None:
        tel = record.telemetry
        if tel is None:
            self.clear()
            return
        layers = (np.asarray(tel.nn_inputs, dtype=float), np.asarray(tel.nn_hidden, dtype=float),
                  np.asarray(tel.nn_outputs, dtype=float))
        for index, (values, size) in enumerate(zip(layers, LAYER_SIZES, strict=True)):
            if values.shape != (size,):
                raise ValueError(f"telemetry.{('nn_inputs', 'nn_hidden', 'nn_outputs')[index]}: "
                                 f"expected shape ({size},), got {values.shape}")
            if self._cache.changed(f"layer{index}", values):
                self.layers[index].setBrush([self._brushes[activation_level(v)] for v in values])
                for text, value in zip(self.activation_texts[index], values, strict=True):
                    # Values sit inside the node: dark text on the bright end of the map.
                    set_text_item(text, f"{value:.2f}",
                                  (0, 0, 0) if value > 0.6 else (255, 255, 255))
        choice = int(tel.nn_choice)
        correction = float(tel.correction_rad)
        method = str(tel.method)
        if self._cache.changed("choice", (choice, correction, self._corrections_deg, method)):
            if method_uses(method, "uses_network"):
                self._show_choice(choice, correction)
            else:
                self.choice_ring.setData([], [])
                self.choice_label.setText(f"`{method}` does not use the network (its internals: "
                                          f"the Method internals tab)")

    def clear(self) -> None:
        self._cache.clear()
        for layer, size in zip(self.layers, LAYER_SIZES, strict=True):
            # one brush per node: a single brush only sets the default, under the per-node ones
            layer.setBrush([pg.mkBrush(*IDLE_NODE_RGB)] * size)
        for texts in self.activation_texts:
            for text in texts:
                text.setText("")
        self.choice_ring.setData([], [])
        self.choice_label.setText("no step yet")

    def cleanup(self) -> None:
        """Nothing to disconnect: the panel only receives calls."""

    def resizeEvent(self, event: Any) -> None:  # noqa: N802 (Qt override)
        """Keep nodes from overlapping in a short dock: at most 80 % of the row pitch."""
        super().resizeEvent(event)
        pitch_px = self.view.getViewBox().height() / 10.4  # the y range spans 10.4 rows
        size = float(np.clip(0.8 * pitch_px, 8.0, _NODE_SIZE))
        for layer in self.layers:
            layer.setSize(size)
        self.choice_ring.setSize(size + 10)

    def node_colors(self, layer: int) -> list[QColor]:
        """Current fill colours of a layer's nodes (for tests and tooltips)."""
        return [QColor(brush.color()) for brush in self.layers[layer].brushes()]

    def edge_pens(self) -> list[tuple[QColor, float]]:
        """(colour, width) per edge: for hidden j, input i (j outer); then output k, hidden j."""
        return [(QColor(pen.color()), pen.widthF()) for _a, _b, pen in self.edges.segments()]

    # ----- drawing ----------------------------------------------------------------------
    def _show_choice(self, choice: int, correction_rad: float) -> None:
        if choice < 0 or choice >= 8:
            self.choice_ring.setData([], [])
            self.choice_label.setText(
                f"Network not consulted (no obstacle inside the collision radius); "
                f"correction {signed_deg_text(deg(correction_rad))}")
            return
        self.choice_ring.setData(pos=node_positions(2)[choice:choice + 1])
        table = self._corrections_deg[choice]
        applied = deg(correction_rad)
        extra = "" if abs(applied - table) < 0.05 else \
            f"; applied {signed_deg_text(applied)} (human weighting)"
        side = "left (CCW)" if table > 0 else "right (CW)"
        self.choice_label.setText(
            f"<b>Output {choice} → {signed_deg_text(table)}</b> (Table 1, turn {side}){extra}")

    def _draw_edges(self, w_hidden: np.ndarray, w_out: np.ndarray) -> None:
        scale = max(float(np.abs(w_hidden).max()), float(np.abs(w_out).max()), 1e-12)
        segments = []
        for src_layer, weights in ((0, w_hidden), (1, w_out)):
            src = node_positions(src_layer)
            dst = node_positions(src_layer + 1)
            for j in range(weights.shape[0]):  # weights[j, i]: from source i to destination j
                for i in range(weights.shape[1]):
                    w = float(weights[j, i])
                    strength = abs(w) / scale
                    rgb = _POSITIVE if w >= 0 else _NEGATIVE
                    # width in pixels, as a plot curve's (LineSet makes its pens cosmetic)
                    pen = pg.mkPen((*rgb, int(40 + 200 * strength)), width=0.5 + 3.5 * strength)
                    segments.append((QPointF(src[i, 0], src[i, 1]), QPointF(dst[j, 0], dst[j, 1]),
                                     pen))
        self.edges.set_segments(segments)

    def _texts(self, layer: int, labels: Any, anchor: tuple[float, float], dx: float,
               color: tuple[int, int, int] = (230, 230, 230), size: int = 8) -> list[PixelText]:
        items = []
        for (x, y), label in zip(node_positions(layer), labels, strict=True):
            item = PixelText(text=label, color=color, anchor=anchor, point_size=size)
            item.setPos(x + dx, y)
            item.setZValue(12)
            self.view.addItem(item)
            items.append(item)
        return items

    def _load_default_network(self) -> None:
        try:
            from nav.neural import load_default
        except ImportError:
            self.weights_label.setText("no network weights (nav.neural not available)")
            return
        try:
            network = load_default()
        except (OSError, ValueError) as exc:
            self.weights_label.setText(f"default weights not loaded: {exc}")
            return
        self.set_network(network)
