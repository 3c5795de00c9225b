"""A warm spare: a Python process that has imported a service's modules and waits to become it.

``python -m services.launcher.spare MODULE [PKG.MOD:FUNCTION ...]`` imports ``MODULE.__main__``
(and so everything the service needs), calls each preload function (the manifest's ``preload``:
the engine loads its compiled kernels), then blocks on one line of standard input: the
service's arguments as a JSON list. It then runs ``python -m MODULE`` with them in this same
process. End of input without a line (the launcher stopping) exits quietly.

Why: starting a service is mostly starting an interpreter and importing numpy, zenoh, rerun,
pinocchio…: ~0.5–1 s on an idle 2-core machine, 4–30 s on a loaded one. The launcher keeps one
spare per service once the stack is up and restarts a dead service from it, so a restart costs
only what the service does after its imports and preloads (its session, its tokens).
"""

from __future__ import annotations

import importlib
import json
import os
import runpy
import sys


def main(argv: list[str]) -> int:
    """Import ``argv[0]``'s ``__main__``, call the preloads ``argv[1:]``, wait for the
    arguments, run it; its exit status."""
    if not argv:
        print("usage: python -m services.launcher.spare MODULE [MOD:FUNCTION ...]", file=sys.stderr)
        return 2
    module = argv[0]
    importlib.import_module(f"{module}.__main__")
    for call in argv[1:]:
        name, _, function = call.partition(":")
        getattr(importlib.import_module(name), function)()
    # In the launcher's log (prefixed with the service's name): a restart is quick from now on.
    print(f"warm spare ready (pid {os.getpid()})", flush=True)
    line = sys.stdin.readline()
    if not line.strip():
        return 0  # the launcher is stopping: never activated
    args = json.loads(line)
    if not isinstance(args, list) or not all(isinstance(a, str) for a in args):
        print(f"spare {module}: expected a JSON list of arguments, got {line!r}", file=sys.stderr)
        return 2
    sys.argv = [module, *args]
    # As ``python -m module``: its __main__ runs as "__main__", on the modules imported above.
    runpy.run_module(module, run_name="__main__", alter_sys=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
