"""``--require-digest``: on by default with an identity, off without; which commands it refuses."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.robot.__main__ import parse_args
from services.robot.approval import missing_digest
from shared.contract.messages import RobotCommand

DIGEST = "ab" * 32  # a SHA-256 hex digest


@pytest.mark.parametrize(
    ("argv", "required"),
    [
        ([], False),  # the plain loopback stack: older clients keep working
        (["--identity", "ids/robot"], True),  # the secure profile: every client sends digests
        (["--identity", "ids/robot", "--no-require-digest"], False),
        (["--require-digest"], True),
    ],
)
def test_digests_are_required_by_default_only_with_an_identity(
    argv: list[str], required: bool
) -> None:
    config = parse_args(argv)
    assert config.require_digest is required
    assert config.identity == (Path("ids/robot") if "--identity" in argv else None)


def test_only_an_execute_without_a_digest_is_refused_and_only_when_required() -> None:
    bare = RobotCommand("execute", 7, 1.0, "pick_place", 3)
    reason = missing_digest(bare, required=True)
    assert reason is not None and "\n" not in reason
    assert "'pick_place' scene 3 (command 7)" in reason and "--require-digest" in reason
    assert missing_digest(bare, required=False) is None
    named = RobotCommand("execute", 8, 1.0, "pick_place", 3, digest=DIGEST)
    assert missing_digest(named, required=True) is None
    assert missing_digest(RobotCommand("stop", 9, 1.0), required=True) is None  # always obeyed
