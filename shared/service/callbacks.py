"""Subscriber callbacks that cannot die: one bad sample is a throttled warning, not silence.

An exception escaping a Zenoh callback is printed by Zenoh and the sample is lost without the
service knowing; a hostile payload (deep nesting, a huge array) would do that on every sample.
:func:`contained` logs it once per period instead and keeps the callback serving.
"""

from __future__ import annotations

from collections.abc import Callable

import zenoh

from .text import one_line
from .throttle import Throttle


def contained(
    what: str, callback: Callable[[zenoh.Sample], None], throttle: Throttle
) -> Callable[[zenoh.Sample], None]:
    """``callback`` with any exception logged through ``throttle`` (kind ``what``)."""

    def on_sample(sample: zenoh.Sample) -> None:
        try:
            callback(sample)
        except Exception as exc:  # a bug on one sample must not stop the next ones
            text = one_line(f"{what}: sample dropped: {type(exc).__name__}: {exc}")
            throttle.warn(f"callback:{what}", text)

    return on_sample
