"""The test tree's own rule: every test module's file name is unique across tests/.

The levels run apart (make unit, make integration, make e2e), but ``make soak`` and a plain
``pytest`` collect the whole tree, where pytest imports test modules by their file name: two
``test_x.py`` in different levels would stop that collection with an import mismatch.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def test_test_module_names_are_unique_across_the_levels() -> None:
    seen: defaultdict[str, list[str]] = defaultdict(list)
    for path in TESTS.rglob("test_*.py"):
        seen[path.name].append(str(path.relative_to(TESTS)))
    assert len(seen) > 50  # the walk did find the tree
    clashes = {name: paths for name, paths in seen.items() if len(paths) > 1}
    assert not clashes, clashes
