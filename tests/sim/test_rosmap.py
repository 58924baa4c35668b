"""ROS map_server import: YAML subset, PGM/PNG readers, occupancy rules, errors, a BARN map."""

from __future__ import annotations

import json
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from sim.rosmap import load_ros_map, occupancy_from_grey, parse_simple_yaml, read_png
from sim.scenario import ScenarioError

BARN = Path("/work/shared/maps/barn")

# Image rows top to bottom: 0 = black (occupied), 254 = white (free), 205 = grey (unknown).
IMAGE = np.array([[0, 254, 254],
                  [254, 205, 254]], dtype=np.uint8)


def _yaml(folder: Path, image: str, **over) -> Path:
    keys = {"image": image, "resolution": 0.5, "origin": "[1.0, -2.0, 0.0]", "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196, "mode": "trinary"}
    keys.update(over)
    path = folder / "map.yaml"
    path.write_text("# test map\n" + "".join(f"{k}: {v}\n" for k, v in keys.items()
                                             if v is not None))
    return path


def _p5(path: Path, grey: np.ndarray, maxval: int = 255) -> None:
    dtype = ">u2" if maxval > 255 else "u1"
    header = f"P5\n# made by a test\n{grey.shape[1]} {grey.shape[0]}\n{maxval}\n".encode()
    path.write_bytes(header + grey.astype(dtype).tobytes())


def _png(path: Path, pixels: np.ndarray, color_type: int, filters=(0,)) -> None:
    """Minimal PNG encoder; cycles through the given filter types row by row."""
    h, w = pixels.shape[:2]
    bpp = 1 if pixels.ndim == 2 else pixels.shape[2]
    flat = pixels.reshape(h, w * bpp).astype(np.int64)
    raw = bytearray()
    prev = np.zeros(w * bpp, dtype=np.int64)
    for y in range(h):
        f = filters[y % len(filters)]
        row = flat[y]
        left = np.concatenate([np.zeros(bpp, np.int64), row[:-bpp]])
        if f == 0:
            enc = row
        elif f == 1:
            enc = row - left
        elif f == 2:
            enc = row - prev
        elif f == 3:
            enc = row - (left + prev) // 2
        else:
            ul = np.concatenate([np.zeros(bpp, np.int64), prev[:-bpp]])
            p = left + prev - ul
            pa, pb, pc = abs(p - left), abs(p - prev), abs(p - ul)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, prev, ul))
            enc = row - pred
        raw.append(f)
        raw.extend((enc % 256).astype(np.uint8).tobytes())
        prev = row

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, color_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
                     + chunk(b"IDAT", zlib.compress(bytes(raw))) + chunk(b"IEND", b""))


def test_pgm_pixels_to_world(tmp_path):
    _p5(tmp_path / "m.pgm", IMAGE)
    layer = load_ros_map(_yaml(tmp_path, "m.pgm"))
    # Flipped: raster row 0 is the image's bottom row.
    assert layer.occupied.tolist() == [[False, False, False], [True, False, False]]
    assert layer.unknown.tolist() == [[False, True, False], [False, False, False]]
    assert layer.resolution_m == 0.5 and layer.origin_xy == (1.0, -2.0)
    # The black pixel (image top-left) covers x in [1, 1.5], y in [-1.5, -1].
    assert layer.occupied_at(1.25, -1.25)
    assert not layer.occupied_at(1.25, -1.75)
    x, y = layer.cell_to_world(1, 0)
    assert (float(x), float(y)) == (1.25, -1.25)
    assert layer.extent_m == (1.0, -2.0, 2.5, -1.0)
    assert layer.source.endswith("map.yaml")


def test_p2_ascii_and_16_bit(tmp_path):
    (tmp_path / "a.pgm").write_text("P2\n# comment\n3 2\n# another\n255\n0 254 254\n254 205 254\n")
    assert load_ros_map(_yaml(tmp_path, "a.pgm")).occupied.tolist() == [
        [False, False, False], [True, False, False]]
    _p5(tmp_path / "w.pgm", IMAGE.astype(np.int64) * 257, maxval=65535)
    layer = load_ros_map(_yaml(tmp_path, "w.pgm"))
    assert layer.occupied.tolist() == [[False, False, False], [True, False, False]]
    assert layer.unknown.tolist() == [[False, True, False], [False, False, False]]


def test_negate_inverts_black_and_white(tmp_path):
    _p5(tmp_path / "m.pgm", IMAGE)
    layer = load_ros_map(_yaml(tmp_path, "m.pgm", negate=1))
    # negate: p = value / 255, so white (254) is occupied, black free; 205 -> p = 0.80 occupied.
    assert layer.occupied.tolist() == [[True, True, True], [False, True, True]]


def test_thresholds_by_hand():
    grey = np.array([[89.0, 90.0, 204.0, 206.0]])
    # p = (255 - g) / 255: 0.651, 0.647, 0.2, 0.192 against occupied 0.65 / free 0.196
    occ, unk = occupancy_from_grey(grey, None, "trinary", False, 0.65, 0.196)
    assert occ.tolist() == [[True, False, False, False]]
    assert unk.tolist() == [[False, True, True, False]]
    # raw: the value is the occupancy in percent; above 100 = unknown.
    occ, unk = occupancy_from_grey(np.array([[0.0, 65.0, 66.0, 100.0, 255.0]]), None, "raw",
                                   False, 0.65, 0.196)
    assert occ.tolist() == [[False, False, True, True, False]]
    assert unk.tolist() == [[False, False, False, False, True]]
    # scale: a transparent free-looking pixel is unknown.
    occ, unk = occupancy_from_grey(np.array([[254.0, 254.0]]), np.array([[255.0, 0.0]]),
                                   "scale", False, 0.65, 0.196)
    assert occ.tolist() == [[False, False]] and unk.tolist() == [[False, True]]


@pytest.mark.parametrize("filters", [(0,), (1,), (2,), (3,), (4,), (0, 1, 2, 3, 4)])
def test_png_grey_and_rgb_all_filters(tmp_path, filters):
    rng = np.random.default_rng(3)
    grey = rng.integers(0, 256, (6, 5)).astype(np.uint8)
    _png(tmp_path / "g.png", grey, 0, filters)
    g, alpha = read_png((tmp_path / "g.png").read_bytes())
    assert np.array_equal(g, grey.astype(float)) and alpha is None
    rgb = rng.integers(0, 256, (4, 3, 3)).astype(np.uint8)
    _png(tmp_path / "c.png", rgb, 2, filters)
    g, _ = read_png((tmp_path / "c.png").read_bytes())
    assert np.allclose(g, rgb.astype(float).mean(axis=2))


def test_png_map_and_rgba(tmp_path):
    _png(tmp_path / "m.png", IMAGE, 0, (1, 4))
    layer = load_ros_map(_yaml(tmp_path, "m.png"))
    assert layer.occupied.tolist() == [[False, False, False], [True, False, False]]
    rgba = np.zeros((1, 2, 4), dtype=np.uint8)
    rgba[0, 0] = (0, 0, 0, 255)
    rgba[0, 1] = (254, 254, 254, 0)
    _png(tmp_path / "a.png", rgba, 6)
    layer = load_ros_map(_yaml(tmp_path, "a.png", mode="scale"))
    assert layer.occupied.tolist() == [[True, False]] and layer.unknown.tolist() == [[False, True]]


@pytest.mark.parametrize("setup, message", [
    (lambda d: _yaml(d, "none.pgm"), "map.yaml: image: image file 'none.pgm' not found"),
    (lambda d: (d.joinpath("m.pgm").write_bytes(b"JUNK"), _yaml(d, "m.pgm"))[1],
     "map.yaml: image: m.pgm: not a PGM file"),
    (lambda d: (d.joinpath("m.pgm").write_bytes(b"P5\n3 2\n255\n\x00\x01"), _yaml(d, "m.pgm"))[1],
     "image: m.pgm: truncated PGM data: 2 of 6 bytes"),
    (lambda d: (d.joinpath("m.png").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00"),
                _yaml(d, "m.png"))[1], "image: m.png: truncated PNG"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", resolution=None))[1],
     "map.yaml: resolution: missing"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", resolution="fine"))[1],
     "resolution: must be a number"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", origin="[0.0, 0.0, 0.5]"))[1],
     "origin: yaw 0.5 rad is not supported"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", origin="[0.0, 0.0]"))[1],
     "origin: must be [x, y, yaw]"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", mode="fancy"))[1],
     "mode: must be trinary, scale or raw"),
    (lambda d: (_p5(d / "m.pgm", IMAGE), _yaml(d, "m.pgm", free_thresh=0.9))[1],
     "free_thresh: need 0 <= free_thresh <= occupied_thresh"),
    (lambda d: d / "absent.yaml", "absent.yaml: file not found"),
])
def test_bad_maps_raise_scenario_error(tmp_path, setup, message):
    path = setup(tmp_path)
    with pytest.raises(ScenarioError) as err:
        load_ros_map(path)
    assert message in str(err.value)


def test_yaml_parser_strictness():
    assert parse_simple_yaml("a: 1\nb: [1, 2.5, -3]\nc: 'x # y'  # note\n") == {
        "a": 1, "b": [1, 2.5, -3], "c": "x # y"}
    with pytest.raises(ValueError, match="expected 'key: value'"):
        parse_simple_yaml("just words\n")


@pytest.mark.skipif(not BARN.is_dir(), reason="BARN maps not present")
def test_a_barn_map_loads():
    index = json.loads((BARN / "index.json").read_text())
    entry = index[0]
    layer = load_ros_map(BARN / entry["map"])
    rows, cols = layer.occupied.shape
    assert layer.resolution_m == 0.05 and rows > 0 and cols > 0
    x, y = entry["start"][:2]
    xmin, ymin, xmax, ymax = layer.extent_m
    assert xmin <= x <= xmax and ymin <= y <= ymax
    assert not layer.occupied_at(x, y)  # the benchmark's start is free
    assert 0 < layer.occupied.mean() < 0.5
