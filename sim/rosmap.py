"""ROS map_server maps (YAML + PGM/PNG) -> RasterLayer, with no dependency beyond numpy + zlib.

The YAML is the map_server one: `key: value` lines, `#` comments, `[a, b, c]` lists. Keys:
image (path relative to the YAML), resolution [m/pixel], origin [x, y, yaw] (world pose of the
lower-left pixel; yaw must be 0: rotated maps are rejected), negate (0/1), occupied_thresh,
free_thresh, mode (trinary | scale | raw; default trinary). Unknown keys are ignored, as
map_server does. Occupancy follows map_server (docs/scenario-format.md has the details):

    grey = mean of the colour channels (alpha excluded), scaled to 0..255
    if negate: grey = 255 - grey
    trinary/scale: p = (255 - grey) / 255; occupied when p > occupied_thresh;
                   free when p < free_thresh; otherwise unknown (scale: also alpha < 255)
    raw:           the value grey (0..100) is the occupancy in percent: occupied when
                   grey / 100 > occupied_thresh; grey > 100 (e.g. 255 = -1) is unknown

Unknown cells are kept in RasterLayer.unknown for display and are FREE for sensing/collision.
"""

from __future__ import annotations

import os
import struct
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from sim.errors import ScenarioError
from sim.raster import RasterLayer

MAX_PIXELS = 50_000_000  # refuse absurd images rather than exhausting memory
MAX_ORIGIN_M = 10_000.0  # as a scenario's coordinates (sim/scenario.py MAX_COORD_M)
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


class _MapError(ValueError):
    """Internal: (field, why) raised by the parsers, turned into ScenarioError with the file."""

    def __init__(self, field: str, why: str):
        super().__init__(field, why)
        self.field, self.why = field, why


# ----------------------------------------------------------------------------------------------
# YAML subset
# ----------------------------------------------------------------------------------------------


def _scalar(text: str) -> Any:
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "'\"":
        return text[1:-1]
    low = text.lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def parse_simple_yaml(text: str) -> dict[str, Any]:
    """Parse `key: value` lines (scalars or one-line [a, b] lists). Raises _MapError on junk."""
    out: dict[str, Any] = {}
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = _strip_comment(raw)
        if not line.strip() or line.strip() == "---":
            continue
        key, sep, value = line.partition(":")
        key = key.strip()
        if not sep or not key or " " in key:
            raise _MapError(f"line {lineno}", f"expected 'key: value', got {_short(raw.strip())}")
        value = value.strip()
        if value.startswith("["):
            if not value.endswith("]"):
                raise _MapError(key, f"unterminated list on line {lineno}")
            inner = value[1:-1].strip()
            out[key] = [_scalar(v) for v in inner.split(",")] if inner else []
        else:
            out[key] = _scalar(value)
    return out


def _strip_comment(line: str) -> str:
    """Drop a '#' comment (one at the start or after whitespace, outside quotes)."""
    quote = ""
    for i, ch in enumerate(line):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip()
    return line.rstrip()


# ----------------------------------------------------------------------------------------------
# Image readers: return (height, width, channels) uint16 arrays scaled so maxval -> 255.0 floats
# ----------------------------------------------------------------------------------------------


def read_pgm(data: bytes) -> np.ndarray:
    """Decode a P5 (binary) or P2 (ASCII) PGM. Returns (rows, cols) float grey in 0..255, row 0
    = the image's top row. Raises _MapError for malformed or truncated data."""
    if data[:2] not in (b"P5", b"P2"):
        raise _MapError("image", "not a PGM file (expected P5 or P2 magic)")
    magic = data[:2]
    tokens: list[bytes] = []
    pos = 2
    n = len(data)
    while len(tokens) < 3:  # width, height, maxval; '#' comments to end of line
        while pos < n and data[pos:pos + 1].isspace():
            pos += 1
        if pos >= n:
            raise _MapError("image", "truncated PGM header")
        if data[pos:pos + 1] == b"#":
            end = data.find(b"\n", pos)
            pos = n if end < 0 else end + 1
            continue
        start = pos
        while pos < n and not data[pos:pos + 1].isspace() and data[pos:pos + 1] != b"#":
            pos += 1
        tokens.append(data[start:pos])
    try:
        width, height, maxval = (int(t) for t in tokens)
    except ValueError:
        raise _MapError("image", f"bad PGM header values {_short(tokens)}") from None
    if width <= 0 or height <= 0 or width * height > MAX_PIXELS:
        raise _MapError("image", f"bad PGM size {width}x{height}")
    if not 0 < maxval <= 65535:
        raise _MapError("image", f"bad PGM maxval {maxval}")
    count = width * height
    if magic == b"P5":
        pos += 1  # exactly one whitespace byte after maxval
        dtype = np.dtype(">u2") if maxval > 255 else np.dtype("u1")
        need = count * dtype.itemsize
        if n - pos < need:
            raise _MapError("image", f"truncated PGM data: {n - pos} of {need} bytes")
        pixels = np.frombuffer(data, dtype=dtype, count=count, offset=pos)
    else:
        values = data[pos:].split()
        too_long = next((i for i, v in enumerate(values) if len(v) > 5), None)
        if too_long is not None:  # maxval <= 65535: more than 5 digits is out of range
            raise _MapError("image", f"P2 PGM value {too_long + 1} ({_short(values[too_long])}) "
                            "is outside 0..maxval")
        try:
            pixels = np.array(values, dtype=np.int64)
        except (ValueError, OverflowError):
            raise _MapError("image", "non-numeric value in P2 PGM data") from None
        if pixels.size < count:
            raise _MapError("image", f"truncated PGM data: {pixels.size} of {count} values")
        pixels = pixels[:count]
        if pixels.min() < 0 or pixels.max() > maxval:
            raise _MapError("image", "P2 PGM value outside 0..maxval")
    return pixels.reshape(height, width).astype(float) * (255.0 / maxval)


def _unfilter(raw: bytes, height: int, width: int, bpp: int) -> np.ndarray:
    """Undo the PNG per-scanline filters. Returns (height, width * bpp) uint8."""
    stride = width * bpp
    if len(raw) < height * (stride + 1):
        raise _MapError("image", "truncated PNG image data")
    rows = np.frombuffer(raw, dtype=np.uint8, count=height * (stride + 1)).reshape(
        height, stride + 1)
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int64)
    for y in range(height):
        ftype = int(rows[y, 0])
        line = rows[y, 1:].astype(np.int64)
        if ftype == 0:
            cur = line
        elif ftype == 1:  # Sub: running sum per channel, vectorised with cumsum
            cur = np.cumsum(line.reshape(width, bpp), axis=0).reshape(-1) % 256
        elif ftype == 2:  # Up
            cur = (line + prev) % 256
        elif ftype in (3, 4):  # Average / Paeth depend on the reconstructed left byte
            cur = np.zeros(stride, dtype=np.int64)
            lst, up = line.tolist(), prev.tolist()
            res = [0] * stride
            for i in range(stride):
                left = res[i - bpp] if i >= bpp else 0
                if ftype == 3:
                    res[i] = (lst[i] + (left + up[i]) // 2) & 0xFF
                else:
                    ul = up[i - bpp] if i >= bpp else 0
                    p = left + up[i] - ul
                    pa, pb, pc = abs(p - left), abs(p - up[i]), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else (up[i] if pb <= pc else ul)
                    res[i] = (lst[i] + pred) & 0xFF
            cur = np.array(res, dtype=np.int64)
        else:
            raise _MapError("image", f"bad PNG filter type {ftype} on row {y}")
        out[y] = cur
        prev = cur
    return out


def read_png(data: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """Decode a non-interlaced 8-bit PNG (grey, grey+alpha, RGB, RGBA, palette) with zlib.

    Returns (grey (rows, cols) float 0..255 = mean of colour channels, alpha (rows, cols) float
    0..255 or None). Raises _MapError for anything malformed, truncated or unsupported."""
    if not data.startswith(_PNG_SIGNATURE):
        raise _MapError("image", "not a PNG file (bad signature)")
    pos = len(_PNG_SIGNATURE)
    header = None
    palette = None
    idat = []
    while True:
        if pos + 8 > len(data):
            raise _MapError("image", "truncated PNG (no IEND chunk)")
        length, ctype = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = data[pos + 8 + length:pos + 12 + length]
        if len(body) < length or len(crc) < 4:
            raise _MapError("image", f"truncated PNG chunk {ctype!r}")
        if zlib.crc32(ctype + body) != struct.unpack(">I", crc)[0]:
            raise _MapError("image", f"PNG chunk {ctype!r} fails its CRC check")
        pos += 12 + length
        if ctype == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif ctype == b"PLTE":
            palette = np.frombuffer(body, dtype=np.uint8).reshape(-1, 3)
        elif ctype == b"IDAT":
            idat.append(body)
        elif ctype == b"IEND":
            break
    if header is None:
        raise _MapError("image", "PNG without IHDR")
    width, height, depth, color, _comp, _filt, interlace = header
    if width == 0 or height == 0 or width * height > MAX_PIXELS:
        raise _MapError("image", f"bad PNG size {width}x{height}")
    if depth != 8:
        raise _MapError("image", f"PNG bit depth {depth} not supported (8 only)")
    if interlace:
        raise _MapError("image", "interlaced PNG not supported")
    channels = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}.get(color)
    if channels is None:
        raise _MapError("image", f"bad PNG colour type {color}")
    need = height * (width * channels + 1)  # filter byte + samples per row
    try:  # never inflate more than the image needs (a small file can expand to gigabytes)
        raw = zlib.decompressobj().decompress(b"".join(idat), need)
    except zlib.error as exc:
        raise _MapError("image", f"corrupt PNG image data ({exc})") from None
    px = _unfilter(raw, height, width, channels).reshape(height, width, channels)
    if color == 3:
        if palette is None or px.max() >= len(palette):
            raise _MapError("image", "palette PNG with missing or short PLTE")
        rgb = palette[px[..., 0]].astype(float)
        return rgb.mean(axis=2), None
    px = px.astype(float)
    has_alpha = color in (4, 6)
    colour = px[..., :-1] if has_alpha else px
    return colour.mean(axis=2), (px[..., -1] if has_alpha else None)


# ----------------------------------------------------------------------------------------------
# Map -> occupancy
# ----------------------------------------------------------------------------------------------


def occupancy_from_grey(grey: np.ndarray, alpha: np.ndarray | None, mode: str, negate: bool,
                        occupied_thresh: float, free_thresh: float
                        ) -> tuple[np.ndarray, np.ndarray]:
    """map_server's rule. grey, alpha: (rows, cols) 0..255. Returns (occupied, unknown) bool."""
    g = 255.0 - grey if negate else grey
    if mode == "raw":
        occupied = (g <= 100.0) & (g / 100.0 > occupied_thresh)
        return occupied, g > 100.0
    p = (255.0 - g) / 255.0
    occupied = p > occupied_thresh
    unknown = ~occupied & ~(p < free_thresh)
    if mode == "scale" and alpha is not None:
        unknown |= ~occupied & (alpha < 255.0)
    return occupied, unknown


def _number(meta: dict[str, Any], key: str, default: Any = None) -> float:
    value = meta.get(key, default)
    if value is None:
        raise _MapError(key, "missing")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _MapError(key, f"must be a number, got {_short(value)}")
    finite = _finite_float(value)
    if finite is None:
        raise _MapError(key, f"must be a finite number, got {_short(value)}")
    return finite


def _finite_float(value: Any) -> float | None:
    """float(value) when it is a finite number (an int too large for a float is not)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        v = float(value)
    except OverflowError:
        return None
    return v if np.isfinite(v) else None


def _short(value: Any, limit: int = 40) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _load(yaml_path: Path) -> RasterLayer:
    try:
        text = yaml_path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise _MapError("", "file not found") from None
    except IsADirectoryError:
        raise _MapError("", "is a folder, not a file") from None
    except OSError as exc:
        raise _MapError("", f"cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError as exc:
        raise _MapError("", f"not UTF-8 text (byte {exc.start})") from None
    except ValueError:  # an embedded NUL: no file can have that name
        raise _MapError("", "not a usable file name") from None
    meta = parse_simple_yaml(text)
    image = meta.get("image")
    if not isinstance(image, str) or not image:
        raise _MapError("image", "missing or not a file name")
    resolution = _number(meta, "resolution")
    if not 0 < resolution <= 100:
        raise _MapError("resolution", f"must be in (0, 100] m/pixel, got {resolution:g}")
    origin = meta.get("origin")
    if not isinstance(origin, list) or len(origin) != 3 or not all(
            _finite_float(v) is not None for v in origin):
        raise _MapError("origin", f"must be [x, y, yaw] finite numbers, got {_short(origin)}")
    origin = [float(v) for v in origin]
    if max(abs(origin[0]), abs(origin[1])) > MAX_ORIGIN_M:
        raise _MapError("origin", f"x and y must be within +-{MAX_ORIGIN_M:g} m, got "
                        f"{origin[0]:g}, {origin[1]:g}")
    if abs(origin[2]) > 1e-9:
        raise _MapError("origin", f"yaw {origin[2]:g} rad is not supported (rotated maps): "
                        "rotate the image instead")
    negate = meta.get("negate", 0)
    if negate not in (0, 1) or not isinstance(negate, (int, bool)):
        raise _MapError("negate", f"must be 0 or 1, got {_short(negate)}")
    occ_th = _number(meta, "occupied_thresh", 0.65)
    free_th = _number(meta, "free_thresh", 0.196)
    if not 0.0 <= free_th <= occ_th <= 1.0:
        raise _MapError("free_thresh", "need 0 <= free_thresh <= occupied_thresh <= 1, got "
                        f"{free_th:g} and {occ_th:g}")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale", "raw"):
        raise _MapError("mode", f"must be trinary, scale or raw, got {_short(mode)}")
    image_path = Path(image) if os.path.isabs(image) else yaml_path.parent / image
    try:
        data = image_path.read_bytes()
    except FileNotFoundError:
        raise _MapError("image", f"image file {_short(image)} not found") from None
    except OSError as exc:
        raise _MapError("image", f"cannot read image {_short(image)}: "
                        f"{exc.strerror or exc}") from None
    except ValueError:  # an embedded NUL byte
        raise _MapError("image", f"{_short(image)} is not a usable file name") from None
    suffix = image_path.suffix.lower()
    try:
        if data.startswith(_PNG_SIGNATURE) or suffix == ".png":
            grey, alpha = read_png(data)
        else:
            grey, alpha = read_pgm(data), None
    except _MapError as exc:
        raise _MapError("image", f"{image}: {exc.why}") from None
    except (struct.error, ValueError) as exc:
        raise _MapError("image", f"{image}: unreadable ({exc})") from None
    occupied, unknown = occupancy_from_grey(grey, alpha, mode, bool(negate), occ_th, free_th)
    # The image's top row is the highest y; RasterLayer row 0 is the lowest y.
    return RasterLayer(occupied=np.ascontiguousarray(occupied[::-1]), resolution_m=resolution,
                       origin_xy=(float(origin[0]), float(origin[1])),
                       unknown=np.ascontiguousarray(unknown[::-1]))


def load_ros_map(yaml_path: str | os.PathLike) -> RasterLayer:
    """Load a map_server YAML + image as a RasterLayer (source = yaml_path as given).

    Raises ScenarioError("map.yaml: field: why") for a missing/bad file, key or image."""
    path = Path(yaml_path)
    try:
        layer = _load(path)
    except _MapError as exc:
        raise ScenarioError(exc.field, exc.why, path.name) from None
    layer.source = str(yaml_path)
    layer.path = str(path.resolve())
    return layer


def write_pgm(path: str | os.PathLike, grey: np.ndarray) -> None:
    """Write a (rows, cols) uint8 array as a binary P5 PGM (row 0 = the image's top row)."""
    grey = np.asarray(grey, dtype=np.uint8)
    header = f"P5\n{grey.shape[1]} {grey.shape[0]}\n255\n".encode("ascii")
    Path(path).write_bytes(header + grey.tobytes())
