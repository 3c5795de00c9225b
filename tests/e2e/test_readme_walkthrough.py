"""The README's walk-through, as written and in order, on one fresh ``make up``.

Every ``.venv/bin/pbd`` line of the README's shell blocks runs in the README's order, in a
folder that looks like the repository (its code, examples and deploy files linked, an empty
``recordings/``), against a launched stack (``PBD_CONNECT``: the launcher's free port). Each
must exit 0. Left out, saying why: the ``make`` lines (they start or open things: ``make up``
is the stack itself, ``make replay`` needs a display), ``pbd eval`` (the evaluation runs take
minutes to hours, tests/integration/evaluation runs them small) and the secure block (its own
``make up SECURE=1``, tests/e2e/test_security_up.py). A bare ``pbd watch`` (it streams until
Ctrl-C) must print an update, then gets SIGINT.
"""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from launched_stack import launched
from service_procs import REPO

README = REPO / "README.md"
#: What the walk-through needs of the repository, linked into its folder.
LINKED = ("shared", "services", "deploy")
COMMAND_TIMEOUT_S = 180.0  # [s] the paper-law adapt takes ~30 s on a busy 2-core machine


def readme_commands(text: str) -> list[str]:
    """The ``.venv/bin/pbd`` lines of the README's ``sh`` blocks, comments cut, in order.

    A block that starts a cell of its own (``make up`` with settings: ``SECURE=1``,
    ``BACKEND=franka``) talks to that cell, not to the default stack the walk-through runs on:
    it is left out."""
    commands = []
    for block in re.findall(r"```sh\n(.*?)```", text, flags=re.S):
        if re.search(r"^make up \w+=", block, flags=re.M):
            continue
        for line in block.splitlines():
            line = line.split("  #", 1)[0].strip()
            if line.startswith(".venv/bin/pbd ") and not line.startswith(".venv/bin/pbd eval "):
                commands.append(line)
    return commands


def test_the_readme_lists_the_walk_through() -> None:
    commands = readme_commands(README.read_text(encoding="utf-8"))
    assert commands[0] == ".venv/bin/pbd status"
    assert any("scene move box" in c for c in commands)
    assert commands.index(".venv/bin/pbd teach stop") < commands.index(
        ".venv/bin/pbd engine load sweep"
    )


def _folder(tmp_path: Path) -> Path:
    home = tmp_path / "repo"
    home.mkdir()
    for name in LINKED:
        (home / name).symlink_to(REPO / name)
    (home / ".venv").symlink_to(Path(sys.executable).parents[1])
    (home / "recordings").mkdir()
    return home


def _watch_until_an_update(argv: list[str], home: Path, env: dict[str, str]) -> None:
    proc = subprocess.Popen(
        argv, cwd=home, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    assert proc.stdout is not None
    try:
        first = proc.stdout.readline()
        assert first.startswith("trajectory "), first
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30.0)


def test_every_command_of_the_readme_runs_in_order_on_a_fresh_stack(tmp_path: Path) -> None:
    home = _folder(tmp_path)
    commands = readme_commands(README.read_text(encoding="utf-8"))
    with launched(tmp_path / "stack", "--no-spares") as up:
        env = {**os.environ, "PBD_CONNECT": up.endpoint}
        done: list[str] = []
        for command in commands:
            argv = shlex.split(command)
            if argv[1:] == ["watch"]:
                _watch_until_an_update(argv, home, env)
                continue
            # Globs as the shell expands them (the calibration views).
            argv = [a for arg in argv for a in (sorted(map(str, home.glob(arg))) or [arg])]
            result = subprocess.run(
                argv, cwd=home, env=env, capture_output=True, text=True,
                timeout=COMMAND_TIMEOUT_S, check=False,
            )  # fmt: skip
            output = result.stdout + result.stderr
            assert result.returncode == 0, (
                f"{command} exited {result.returncode}:\n{output}\nafter:\n" + "\n".join(done)
            )
            done.append(f"{command}\n  {output.strip()[:300]}")
        executed = [d for d in done if d.startswith(".venv/bin/pbd robot execute")]
        assert len(executed) == 2 and all("finished trajectory" in d for d in executed), executed
    assert (home / "recordings" / "calib.yml").is_file()
    assert (home / "recordings" / "paper.json").is_file()


@pytest.mark.parametrize("line", ["make replay", ".venv/bin/pbd eval synthetic -o x"])
def test_what_the_walk_through_leaves_out(line: str) -> None:
    assert readme_commands(f"```sh\n{line}\n```\n") == []
