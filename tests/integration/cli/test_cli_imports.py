"""pbd imports only the command it runs (start-up time): checked in a fresh interpreter, since
this test process has imported everything already."""

from __future__ import annotations

import subprocess
import sys


def test_pbd_imports_only_the_command_it_runs() -> None:
    # Run in a fresh interpreter: this test process has imported everything already.
    code = (
        "import sys; from shared.cli.main import main; main(['scene', '--help']); "
        "print(sorted(m for m in ('shared.cli.eval', 'shared.cli.adapt', 'numba', 'matplotlib') "
        "if m in sys.modules))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=60
    )
    assert done.stdout.strip().splitlines()[-1] == "[]"
