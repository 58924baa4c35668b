"""The protocol's test vectors: docs/protocol-vectors.json is what the codec makes, every vector
decodes to its fields and encodes back to its bytes, every reject is rejected and counted, and
the hex in docs/protocol.md is the same as in the file."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from hardware import protocol as p
from hardware.protocol_vectors import build_vectors, message_from_fields

ROOT = Path(__file__).resolve().parents[2]
VECTORS = json.loads((ROOT / "docs" / "protocol-vectors.json").read_text(encoding="utf-8"))
DOC = (ROOT / "docs" / "protocol.md").read_text(encoding="utf-8")


def test_the_committed_file_is_what_the_codec_makes():
    # Regenerate with: python -m hardware.protocol_vectors docs/protocol-vectors.json
    assert VECTORS == build_vectors()
    assert VECTORS["protocol_version"] == p.PROTOCOL_VERSION == 2


@pytest.mark.parametrize("vector", VECTORS["frames"], ids=lambda v: v["name"])
def test_each_frame_vector_decodes_to_its_fields_and_encodes_to_its_bytes(vector):
    wire = bytes.fromhex(vector["hex"])
    decoder = p.Decoder()
    (message,) = decoder.feed(wire)
    assert message == message_from_fields(vector["type"], vector["fields"])
    assert p.encode(message, vector["sequence"]) == wire
    assert wire[3] == vector["type_code"] and wire[4] == vector["sequence"]
    assert decoder.stats.crc_errors == decoder.stats.malformed == 0


@pytest.mark.parametrize("vector", VECTORS["rejects"], ids=lambda v: v["name"])
def test_each_reject_vector_is_refused_and_counted(vector):
    decoder = p.Decoder()
    assert decoder.feed(bytes.fromhex(vector["hex"])) == []
    assert getattr(decoder.stats, vector["counter"]) > 0
    if vector["counter"] != "crc_errors":
        assert decoder.stats.crc_errors == 0  # the CRC was right: the rule is what fails


def test_every_frame_type_has_a_vector_and_the_doc_shows_the_same_bytes():
    assert {v["type_code"] for v in VECTORS["frames"]} == set(p.PAYLOAD_BYTES)
    in_doc = {name: " ".join(hex_text.split()) for name, hex_text in
              re.findall(r"Vector\s+`(\w+)`[^`]*?```\s*([0-9a-f \n]+?)\s*```", DOC)}
    by_name = {v["name"]: v for v in VECTORS["frames"]}
    assert len(in_doc) >= 10
    for name, hex_text in in_doc.items():
        assert name in by_name, f"docs/protocol.md shows vector {name!r}, the file has none"
        assert hex_text == by_name[name]["hex"], name
    assert {by_name[n]["type_code"] for n in in_doc} == set(p.PAYLOAD_BYTES)
