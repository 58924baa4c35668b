"""sim.json_pieces.loads_in_pieces: json.loads's value, or its error, for any text; a
top-level object's lists decoded element by element (not in one call of the C decoder)."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sim.json_pieces as json_pieces
from sim.json_pieces import loads_in_pieces

VALID = [
    '{"obstacles": [{"type": "circle", "x_m": 1, "y_m": 2.5, "radius_m": 0.3},\n'
    '  {"type": "polygon", "points": [[0, 0], [1, 0], [1, 1]]}], "name": "a"}',
    "{}", " \n{ }\t", "[]", "[1, 2]", '"text"', "3.5", "null", "true",
    '{"a": []}', '{"a": [ ]}', '{"a": [[]], "b": {"c": [1, {"d": [2]}]}}',
    '{"a": 1, "a": [2, 3]}',  # a repeated key: the last one, as json.loads
    '{"caf\\u00e9": "\\"quoted\\"", "\\n": [NaN, Infinity, -Infinity, 1e400]}',
    '{"nested": [[[[[1]]]]], "empty": {}, "x": -0.0}',
    '\r\n {"a"\n:\n[\n1\n,\n2\n]\n,\n"b"\t:\t"c"\n}\r\n',
]

INVALID = [
    "", " ", "{", "}", '{"a": [1, 2}', '{"a": [1, 2,]}', '{"a": [1 2]}', '{"a" 1}',
    '{"a": 1,}', '{a: 1}', '{"a": 1} x', '{"a": 1}{}', '{"a": [1, 2]] }', '{"a": "\x01"}',
    '\ufeff{"a": 1}', '{"a": [tru]}', '{"a": [1, 2]', '{"a": 1 "b": 2}',
]


@pytest.mark.parametrize("text", VALID)
def test_the_same_value_as_json_loads(text):
    want = json.loads(text)
    got = loads_in_pieces(text)
    assert json.dumps(got) == json.dumps(want)  # NaN != NaN: compared as text
    assert type(got) is type(want)


@pytest.mark.parametrize("text", INVALID)
def test_the_same_error_as_json_loads(text):
    with pytest.raises(json.JSONDecodeError) as want:
        json.loads(text)
    with pytest.raises(json.JSONDecodeError) as got:
        loads_in_pieces(text)
    assert (got.value.msg, got.value.pos) == (want.value.msg, want.value.pos)


def test_a_long_list_is_decoded_one_element_a_call(monkeypatch):
    calls: list[int] = []
    decoder = json.JSONDecoder()

    class Counting:
        def raw_decode(self, text, at):
            value, end = decoder.raw_decode(text, at)
            calls.append(end - at)
            return value, end

    monkeypatch.setattr(json_pieces, "_DECODER", Counting())
    monkeypatch.setattr(json_pieces.json, "loads", lambda *_a, **_k: pytest.fail("whole"))
    items = [{"type": "circle", "x_m": float(i), "y_m": 0.0, "radius_m": 0.5}
             for i in range(1000)]
    text = json.dumps({"name": "many", "obstacles": items})
    assert loads_in_pieces(text) == {"name": "many", "obstacles": items}
    assert len(calls) == 1 + 1000  # the name, then each obstacle on its own
    assert max(calls) == len(json.dumps(items[-1]))


# -- any JSON text, and any damage to it -------------------------------------------------------

_SCALARS = (st.none() | st.booleans() | st.integers(-10**20, 10**20)
            | st.floats(allow_nan=False) | st.text(max_size=8))
_VALUES = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=4)
                       | st.dictionaries(st.text(max_size=5), inner, max_size=4), max_leaves=20)
_SPACE = st.sampled_from(["", " ", "\n", "\t ", "\r\n  "])


def _same_outcome(text: str) -> None:
    try:
        want = json.loads(text)
    except json.JSONDecodeError as exc:
        with pytest.raises(json.JSONDecodeError) as got:
            loads_in_pieces(text)
        assert (got.value.msg, got.value.pos) == (exc.msg, exc.pos)
        return
    assert json.dumps(loads_in_pieces(text)) == json.dumps(want)


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.text(max_size=5), _VALUES, max_size=5), _SPACE, st.booleans())
def test_any_object_reads_as_json_loads_reads_it(value, space, indented):
    text = json.dumps(value, indent=2 if indented else None)
    _same_outcome(space + text + space)


@settings(max_examples=400, deadline=None)
@given(st.dictionaries(st.text(max_size=5), _VALUES, min_size=1, max_size=5),
       st.integers(0, 10**6), st.integers(0, 3), st.sampled_from(["", ",", "]", "}", "[", "{",
                                                                  '"', ":", "x", " "]))
def test_any_damaged_object_fails_or_reads_as_json_loads(value, at, cut, insert):
    text = json.dumps(value)
    k = at % (len(text) + 1)
    _same_outcome(text[:k] + insert + text[k + cut:])
