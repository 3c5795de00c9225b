"""End to end, as ``make up`` runs it: a cup moved out of the camera's view is lost; the robot
stops the motion resting on it, refuses to execute again while it is lost, and executes once the
camera sees it again.

The launcher starts every service (perception with the simulated camera); the test drives the
stack with ``pbd`` commands, as a user would, one of them (the execution the loss interrupts)
in a second process.
"""

from __future__ import annotations

import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
from launched_stack import TOPICS, Up, watching
from service_procs import REPO, wait_until

from shared.cli.main import main as pbd
from shared.client import Cell

PBD = Path(sys.executable).parent / "pbd"
OUT_OF_VIEW = ("1.5", "0", "0.045")  # [m] beyond the camera's x ≈ −0.1…0.86 m
IN_VIEW = ("0.53", "-0.12", "0.045")  # [m] the README's teach-and-execute cup
AGO = r"\d+\.\d s ago"


def test_a_lost_cup_stops_and_refuses_the_execution_and_a_cup_seen_again_executes(
    shared_stack: Up, capsys: pytest.CaptureFixture[str]
) -> None:
    # The stack the e2e tests share: pick_place loaded, the cup in view wherever the examples
    # left it (the examples run first); this test too leaves it in view.
    with watching(shared_stack) as (session, _):
        up = shared_stack
        # A loaded machine (five interpreters on two cores) may take more than the default 1 s.
        hub = ["--connect", up.endpoint, "--connect-timeout", "10"]
        try:
            # The motion rests on the cup until 3.56 s of its 5.8 s; the loss arrives ~1.5 s
            # after the move, so the arm is still on its way to the grasp: it stops.
            running = subprocess.Popen(
                [str(PBD), "robot", "execute", *hub], cwd=REPO, text=True, stderr=subprocess.PIPE
            )
            robot = Cell(session, TOPICS, 5.0, None).robot
            wait_until(lambda: robot.status().motion == "executing", 30.0, "a motion")
            start = time.monotonic()
            assert pbd(["scene", "move", "cup", "--xyz", *OUT_OF_VIEW, *hub]) == 0
            moved_s = time.monotonic() - start
            assert "cup moved out of the camera's view: lost in scene" in capsys.readouterr().err
            _, stopped = running.communicate(timeout=30.0)
            stop_s = time.monotonic() - start
            assert running.returncode == 1, stopped
            assert re.search(f"robot refused: execute 'pick_place': cup lost {AGO}", stopped)
            assert re.search(r"the motion still rests on it; stopped at [0-3]\.\d\d s", stopped)
            assert robot.status().motion == "stopped"
            assert pbd(["watch", "--until-converged", "--timeout", "20", *hub]) == 0
            capsys.readouterr()

            assert pbd(["status", *hub]) == 0
            status = capsys.readouterr().out
            assert re.search(f"  cup\\s+lost {AGO}: at its last seen pose", status), status
            assert re.search(r"  tray\s+current", status), status
            assert pbd(["scene", "show", *hub]) == 0
            show = capsys.readouterr().out
            assert re.search(f"  cup .*\\(lost {AGO}: last seen pose\\)", show), show
            assert "tray" in show and show.count("lost") == 1
            assert pbd(["robot", "execute", *hub]) == 1
            refused = capsys.readouterr().err
            assert re.search(f"robot refused: cup lost {AGO}: execute 'pick_place'", refused)
            assert "rests on it" in refused and "not executed" in refused

            assert pbd(["scene", "move", "cup", "--xyz", *IN_VIEW, *hub]) == 0
            assert pbd(["watch", "--until-converged", "--timeout", "20", *hub]) == 0
            capsys.readouterr()
            assert pbd(["status", *hub]) == 0
            assert "lost" not in capsys.readouterr().out
            # Seen again, the cup no longer stops anything. On a loaded 2-core machine the
            # renewing pbd can be starved past the 0.5 s dead man's switch: a watchdog stop is
            # not a refusal and gets another try; a refusal fails the test at once.
            for _ in range(3):
                if pbd(["robot", "execute", *hub]) == 0:
                    break
                assert "robot: watchdog before the end" in capsys.readouterr().err
            else:
                pytest.fail("the watchdog stopped three executions in a row")
            assert "finished" in capsys.readouterr().out
        except BaseException:
            print(up.output()[-6000:])
            raise
    with capsys.disabled():
        print(f"\n{status.strip()}\n{stopped.strip()}\n{refused.strip()}")
        print(f"cup moved out of view → lost in the engine's scene {moved_s:.2f} s, arm stopped")
        print(f"(pbd robot execute exited) {stop_s:.2f} s")
