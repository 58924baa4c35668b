"""`loads_in_pieces(text)`: json.loads, a top-level object's lists decoded element by element.

json's C decoder holds the GIL for the whole call: a 100,000-obstacle scenario (15 MB) took
~0.5 s in one call, and a file read in the workbench's file thread stopped the GUI for that
long. Decoding the top-level object key by key and each list value element by element (each
element one call of the same C decoder) lets other threads run between elements.

Only the two outer levels are walked here, and only on the happy path: at anything unexpected
(malformed JSON, a top level that is not an object) the whole text goes to json.loads, which
returns the value or raises json's own JSONDecodeError for it, with its message and position.
"""

from __future__ import annotations

import json
import re
from typing import Any

_DECODER = json.JSONDecoder()  # the defaults of json.loads
_SPACE = re.compile(r"[ \t\n\r]*")  # JSON's whitespace


class _Unexpected(Exception):
    """The text is not an object of lists and values as expected: json.loads decides."""


def loads_in_pieces(text: str) -> Any:
    """json.loads(text), with the same value or the same JSONDecodeError."""
    try:
        return _object(text)
    except (_Unexpected, json.JSONDecodeError, IndexError):
        return json.loads(text)


def _object(text: str) -> dict[str, Any]:
    skip = _SPACE.match
    at = skip(text, 0).end()
    if text[at] != "{":
        raise _Unexpected
    out: dict[str, Any] = {}
    at = skip(text, at + 1).end()
    if text[at] == "}":
        return _end(text, at + 1, out)
    while True:
        if text[at] != '"':
            raise _Unexpected
        key, at = json.decoder.scanstring(text, at + 1)
        at = skip(text, at).end()
        if text[at] != ":":
            raise _Unexpected
        at = skip(text, at + 1).end()
        if text[at] == "[":
            out[key], at = _list(text, at)
        else:
            out[key], at = _DECODER.raw_decode(text, at)
        at = skip(text, at).end()
        if text[at] == "}":
            return _end(text, at + 1, out)
        if text[at] != ",":
            raise _Unexpected
        at = skip(text, at + 1).end()


def _list(text: str, at: int) -> tuple[list[Any], int]:
    """The list starting at text[at] ("["), decoded element by element; (list, index after)."""
    skip = _SPACE.match
    decode = _DECODER.raw_decode
    items: list[Any] = []
    at = skip(text, at + 1).end()
    if text[at] == "]":
        return items, at + 1
    while True:
        item, at = decode(text, at)
        items.append(item)
        at = skip(text, at).end()
        if text[at] == "]":
            return items, at + 1
        if text[at] != ",":
            raise _Unexpected
        at = skip(text, at + 1).end()


def _end(text: str, at: int, out: dict[str, Any]) -> dict[str, Any]:
    if _SPACE.match(text, at).end() != len(text):  # extra data after the object
        raise _Unexpected
    return out
