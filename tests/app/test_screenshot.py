"""The main window renders to a non-blank PNG mid-run (pixel variance, several distinct colours)."""

from __future__ import annotations

import numpy as np
from PySide6.QtGui import QImage


def image_array(path) -> np.ndarray:
    """(H, W, 4) uint8 RGBA of a PNG file."""
    image = QImage(str(path)).convertToFormat(QImage.Format.Format_RGBA8888)
    ptr = image.constBits()
    return np.frombuffer(ptr, np.uint8, image.sizeInBytes()).reshape(
        image.height(), image.bytesPerLine() // 4, 4)[:, : image.width()].copy()


def test_main_window_screenshot_is_not_blank(main_window, load_bundled, tmp_path, qtbot):
    window = main_window
    window.load_scenario(load_bundled("default"))
    window.show()
    qtbot.waitExposed(window)
    for _ in range(30):
        window.controller.step()
    path = tmp_path / "window.png"
    assert window.grab().save(str(path))
    pixels = image_array(path)
    assert pixels.shape[:2] == (1000, 1600)
    rgb = pixels[:, :, :3].reshape(-1, 3)
    assert rgb.std() > 20.0
    colours = np.unique(rgb[:: 7] // 16, axis=0)  # quantised, so antialiasing does not count
    assert len(colours) >= 20
    # The map shows the run: the true-trail blue (#1f77b4) is present in the map area.
    map_png = tmp_path / "map.png"
    window.map_view.grab().save(str(map_png))
    map_rgb = image_array(map_png)[:, :, :3].reshape(-1, 3).astype(int)
    trail_blue = np.array([0x1F, 0x77, 0xB4])
    assert np.any(np.abs(map_rgb - trail_blue).sum(axis=1) < 40)
