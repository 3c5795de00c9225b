"""Argument types shared by the ``pbd`` commands: each turns bad text into one line argparse
reports as ``--option: <what is wrong>``."""

from __future__ import annotations

import argparse
import math


def number(text: str) -> float:
    """A finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _above_zero(text: str, bound: str) -> float:
    value = number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"must be {bound}, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite float > 0."""
    return _above_zero(text, "> 0")


def non_negative_float(text: str) -> float:
    """A finite float ≥ 0."""
    value = number(text)
    if value < 0.0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number > 0."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def length(text: str) -> float:
    """A length [m] > 0."""
    return _above_zero(text, "a length > 0 m")
