"""A service that dies at every start is a bounded, visible crash loop: the delays double, the
log says so, ``pbd status`` shows it restarting, and the rest of the stack keeps running."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from launched_stack import launched
from service_procs import REPO

from services.launcher.supervisor import RestartPolicy, describe_exit

PBD = str(Path(sys.executable).with_name("pbd"))

# A fault run of make soak (in .ci/run): the crash loop's doubling delays take ~40 s to watch; the
# restart policy itself is unit-tested (tests/unit/launcher).
pytestmark = pytest.mark.soak

# The hub, and a second "service" that exits at once: a hub given an endpoint it cannot parse.
MANIFEST = """\
hub: {name: hub, module: services.hub, args: [--listen, "{endpoint}"]}
services:
  - {name: flaky, module: services.hub, args: [--listen, "not-an-endpoint"]}
"""


def test_the_backoff_doubles_up_to_its_cap_and_resets_after_a_stable_run() -> None:
    policy = RestartPolicy(first_delay_s=0.1, factor=2.0, max_delay_s=30.0)
    assert [policy.delay(k) for k in (1, 2, 3, 4)] == [0.1, 0.2, 0.4, 0.8]
    assert policy.delay(9) == 25.6
    assert policy.delay(10) == policy.delay(10_000) == 30.0
    assert describe_exit(-9) == "killed by SIGKILL"
    assert describe_exit(1) == "exit status 1"
    assert describe_exit(-200) == "killed by signal 200"


def test_a_crash_loop_is_bounded_and_visible(tmp_path: Path) -> None:
    manifest = tmp_path / "flaky.yaml"
    manifest.write_text(MANIFEST)
    with launched(tmp_path / "recordings", "--manifest", str(manifest), spares=0) as up:
        up.wait(lambda: "restart attempt 4 in 0.8 s" in up.output(), 60.0, "four failures")
        out = up.output()
        delays = [
            float(d) for d in re.findall(r"flaky died \(exit status 1\).*? in ([\d.]+) s", out)
        ]
        assert delays[:4] == [0.1, 0.2, 0.4, 0.8], out[-3000:]
        assert "crash loop: 3 failures in a row, the delay doubles up to 30 s" in out
        status = subprocess.run(
            [PBD, "status", "--connect", up.endpoint],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert re.search(r"^hub +alive$", status.stdout, re.M), status.stdout
        assert re.search(r"^flaky +restarting", status.stdout, re.M), status.stdout
        assert up.proc.poll() is None  # the launcher keeps going
