"""Crash-test helper: put versions of one demonstration forever, printing each acknowledged one.

``python demostore_writer.py DB SAMPLES``: version v holds SAMPLES poses at height v/1000 [m], so
the test can check that every acknowledged version is intact after this process is SIGKILLed.
"""

from __future__ import annotations

import sys

import numpy as np

from services.demostore.store import DemoStore
from shared.contract import DemonstrationMsg

NAME = "crash"


def height(version: int) -> float:
    """The z of every pose of ``version`` [m]."""
    return version / 1000.0


def main(db: str, samples: int) -> None:
    poses = np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], (samples, 1))
    times = np.linspace(0.0, samples / 100.0, samples)
    with DemoStore(db) as store:
        expected = store.versions(NAME)[-1] + 1 if store.versions(NAME) else 1
        while True:
            poses[:, 2] = height(expected)
            version = store.put(DemonstrationMsg(NAME, times, poses))
            assert version == expected, (version, expected)
            print(version, flush=True)  # the acknowledgement: put() has returned
            expected += 1


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
