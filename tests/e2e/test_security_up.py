"""``make up SECURE=1``: the whole stack with identities and access control, end to end.

The real launcher with ``--identities`` on a free TLS port: the operator moves the cup, the
engine adapts, the robot executes, and the hub refuses nobody of the stack (every rule the
services need is there); a stranger's identity is refused and the refusal is logged.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from launched_stack import launched
from security_fixtures import make_identities

from shared.cli.main import main as pbd


def test_make_up_secure_runs_the_stack_and_refuses_only_strangers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("RERUN", "off")  # recording is not what this is about: a lighter stack
    make_identities(tmp_path / "ids")
    operator = str(tmp_path / "ids" / "operator")
    with launched(tmp_path / "rec", "--identities", str(tmp_path / "ids"), scheme="tls") as up:
        assert f"export PBD_IDENTITY={operator} PBD_CONNECT={up.endpoint}" in up.output()
        hub = ["--connect", up.endpoint]
        assert (
            pbd(
                [
                    "scene",
                    "move",
                    "cup",
                    "--xyz",
                    "0.55",
                    "-0.05",
                    "0.045",
                    *hub,
                    "--identity",
                    operator,
                ]
            )
            == 0
        )
        assert (
            pbd(["watch", "--until-converged", "--timeout", "60", *hub, "--identity", operator])
            == 0
        )
        assert pbd(["robot", "execute", *hub, "--identity", operator]) == 0
        assert "finished trajectory" in capsys.readouterr().out
        stranger = str(tmp_path / "ids" / "perception")
        assert pbd(["robot", "stop", *hub, "--identity", stranger]) == 2
        assert "access control refused it" in capsys.readouterr().err
        up.wait(
            lambda: "refused: perception may not query on pbd/robot/status" in up.output(),
            10.0,
            "the hub to log the stranger's refusal",
        )
        log = up.output()
    for role in ("demostore", "engine", "perception", "robot", "operator"):
        assert f"session opened: {role} " in log, role
    refused = [line for line in log.splitlines() if "services.hub: refused:" in line]
    assert refused and all("refused: perception may not" in line for line in refused), refused
