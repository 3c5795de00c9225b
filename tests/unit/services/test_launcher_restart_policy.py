"""The launcher's restart policy and exit descriptions, without processes (the crash loop
watched on a launched stack is a make soak run: tests/e2e/test_launcher_crash_loop.py)."""

from __future__ import annotations

import signal

import pytest

from services.launcher.supervisor import RestartPolicy, describe_exit


def test_the_delay_doubles_from_the_first_and_stops_at_the_cap() -> None:
    policy = RestartPolicy(first_delay_s=0.1, factor=2.0, max_delay_s=1.0)
    delays = [policy.delay(k) for k in range(1, 8)]
    assert delays == pytest.approx([0.1, 0.2, 0.4, 0.8, 1.0, 1.0, 1.0])


def test_a_first_restart_is_prompt_and_a_long_crash_loop_does_not_overflow() -> None:
    policy = RestartPolicy()
    assert policy.delay(1) == policy.first_delay_s < 0.5
    assert policy.delay(0) == policy.first_delay_s  # no failure yet counts as the first
    assert policy.delay(10_000) == policy.max_delay_s


@pytest.mark.parametrize(
    ("code", "text"),
    [
        (0, "exit status 0"),
        (3, "exit status 3"),
        (-signal.SIGKILL, "killed by SIGKILL"),
        (-signal.SIGTERM, "killed by SIGTERM"),
        (-200, "killed by signal 200"),
    ],
)
def test_an_exit_is_described_in_words(code: int, text: str) -> None:
    assert describe_exit(code) == text
