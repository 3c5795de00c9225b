"""Property: whatever bytes arrive, decoding gives a valid message or one DecodeError line.

No other exception (RecursionError, MemoryError, OverflowError, a numpy error…) may come out of
:func:`decode`, for any message class and any payload of hostile_payloads.py; and a message it
accepts encodes again. The default run (``make unit``) draws 30 random payloads, ``make soak``
1,000; PBD_FUZZ_EXAMPLES=N sets both counts.
"""

from __future__ import annotations

import os
from typing import Any

import pytest
from hostile_payloads import known_attacks, payloads
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from shared.contract import MESSAGE_TYPES, DecodeError, decode, encode

#: Random payloads of the property in the default run...
EXAMPLES = int(os.environ.get("PBD_FUZZ_EXAMPLES", "30"))
#: ... and in the soak run (``make soak`` sets PBD_FUZZ_EXAMPLES=1000).
SOAK_EXAMPLES = int(os.environ.get("PBD_FUZZ_EXAMPLES", "1000"))
CLASSES = sorted(MESSAGE_TYPES.items())


def decodes_or_refuses(payload: bytes, cls: Any) -> None:
    try:
        msg = decode(payload, cls)
    except DecodeError as exc:
        text = str(exc)
        assert "\n" not in text and len(text) < 2000, text[:300]
        return
    assert decode(encode(msg), cls) is not None


@pytest.mark.parametrize(("schema", "cls"), CLASSES, ids=[s for s, _ in CLASSES])
def test_the_known_attacks_are_refused_or_valid(schema: str, cls: type) -> None:
    for payload in known_attacks(schema):
        decodes_or_refuses(payload, cls)


def _any_payload(data: st.DataObject) -> None:
    schema, cls = data.draw(st.sampled_from(CLASSES), label="class")
    target = data.draw(st.sampled_from([schema, *MESSAGE_TYPES]), label="payload schema")
    decodes_or_refuses(data.draw(payloads(target), label="payload"), cls)


FUZZ = settings(
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@settings(FUZZ, max_examples=EXAMPLES)
@given(st.data())
def test_any_payload_decodes_to_a_valid_message_or_one_decode_error(data: st.DataObject) -> None:
    _any_payload(data)


@pytest.mark.soak
@settings(FUZZ, max_examples=SOAK_EXAMPLES)
@given(st.data())
def test_many_payloads_decode_to_a_valid_message_or_one_decode_error(data: st.DataObject) -> None:
    _any_payload(data)
