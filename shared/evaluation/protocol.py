"""The cross-validation protocol of Experiment 1 (Section IV-A).

"We took the references R_input^D of a demonstration (input) and adapted another demonstration to
these new positions (output) […] Afterwards, we compared the reproduced output trajectory with the
human demonstrated input trajectory" by MSD and R² (:func:`shared.evaluation.metrics.compare`,
which resamples the shorter trajectory with a Hermite spline). Every ordered pair is one case,
self-pairs included (they must be playback: MSD 0, R² 1).

How a case is set up (:func:`pair_case`), where the paper is silent:

- the scene is the input's references and the input's start pose (its first sample), so
  ``Scene.of(input.references, input.poses[0])``;
- an input reference the output does not know (the obstacle of S5 when the output is from S1) is
  passed as an obstacle of the scene: it is in the way, but the output has no relation to keep
  with it;
- an output reference the input lacks (the S5 obstacle when the input is from S1) is dropped from
  the output: that object is not in the input's situation, so nothing may be linked to it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from shared.engine.errors import EngineError
from shared.engine.model import Demonstration, Scene

from .methods import Method
from .metrics import compare

#: ``progress(done, total, label)``, called after every adaptation.
Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class Item:
    """A demonstration with its labels: ``group`` (series, object position), ``user`` (RAIL)."""

    demo: Demonstration
    group: str
    user: str | None = None


@dataclass(frozen=True)
class PairFilter:
    """Which ordered pairs to evaluate (all by default).

    Attributes:
        within_user: only pairs of demonstrations by the same user (items need a ``user``).
        across_groups: only pairs from different groups (no self-pairs then).
    """

    within_user: bool = False
    across_groups: bool = False


@dataclass(frozen=True)
class PairResult:
    """One (output, input, method) case.

    Attributes:
        method: the method's name.
        output / input: demonstration names; output_group / input_group: their groups.
        msd: the paper's MSD [m] (NaN when the case failed).
        r2: the paper's R² (NaN when the case failed).
        seconds: wall-clock time of the reproduction alone [s], metrics excluded.
        converged: the engine's stop criterion was met (None for methods without one).
        iterations: engine iterations (None for other methods).
        error: why the case failed, or "".
    """

    method: str
    output: str
    input: str
    output_group: str
    input_group: str
    msd: float
    r2: float
    seconds: float
    converged: bool | None
    iterations: int | None
    error: str = ""

    @property
    def is_self(self) -> bool:
        """A self-mapping: a demonstration adapted to its own references."""
        return self.output == self.input


def limit_per_group(items: Sequence[Item], count: int | None) -> list[Item]:
    """The first ``count`` items of each group, in their order (all if ``count`` is None)."""
    if count is None:
        return list(items)
    seen: dict[str, int] = {}
    kept = []
    for item in items:
        seen[item.group] = seen.get(item.group, 0) + 1
        if seen[item.group] <= count:
            kept.append(item)
    return kept


def pairs(items: Sequence[Item], pair_filter: PairFilter = PairFilter()) -> list[tuple[int, int]]:
    """Ordered pairs ``(output index, input index)`` of ``items`` that ``pair_filter`` keeps.

    Raises:
        ValueError: ``within_user`` for items without a user.
    """
    if pair_filter.within_user and any(item.user is None for item in items):
        raise ValueError("within_user: these demonstrations have no user labels")
    result = []
    for o, out in enumerate(items):
        for i, inp in enumerate(items):
            if pair_filter.within_user and out.user != inp.user:
                continue
            if pair_filter.across_groups and out.group == inp.group:
                continue
            result.append((o, i))
    return result


def pair_case(output: Demonstration, input_demo: Demonstration) -> tuple[Demonstration, Scene]:
    """The output demonstration and the scene to adapt it to (module docstring)."""
    known = {r.id for r in output.references}
    shared = [r for r in input_demo.references if r.id in known]
    extra = [r for r in input_demo.references if r.id not in known]
    shared_ids = {r.id for r in shared}
    kept = [r for r in output.references if r.id in shared_ids]
    if len(kept) != len(output.references):
        output = output.with_poses(output.poses, kept)
    return output, Scene.of(shared, input_demo.poses[0], extra)


def run_case(method: Method, output: Item, input_item: Item) -> PairResult:
    """Reproduce ``output`` in ``input_item``'s situation with ``method`` and measure it."""
    demo, scene = pair_case(output.demo, input_item.demo)
    converged: bool | None = None
    iterations: int | None = None
    t0 = time.perf_counter()
    try:
        positions = np.asarray(method.reproduce(demo, scene), dtype=np.float64)
        seconds = time.perf_counter() - t0
        if method.engine_log is not None and method.engine_log.last is not None:
            converged = method.engine_log.last.converged
            iterations = method.engine_log.last.iterations
        metrics = compare(positions, input_item.demo.poses)
        msd, r2, error = metrics.msd, metrics.r2, ""
    except (ValueError, ArithmeticError, RuntimeError, EngineError) as exc:
        # One failed case (a singular system, a reproduction that never moves) must not end a
        # run of thousands; it is counted and reported instead.
        seconds = time.perf_counter() - t0
        msd, r2, error = math.nan, math.nan, f"{type(exc).__name__}: {exc}"
    return PairResult(
        method=method.name,
        output=output.demo.name,
        input=input_item.demo.name,
        output_group=output.group,
        input_group=input_item.group,
        msd=msd,
        r2=r2,
        seconds=seconds,
        converged=converged,
        iterations=iterations,
        error=error,
    )


def run_protocol(
    items: Sequence[Item],
    methods: Sequence[Method],
    pair_filter: PairFilter = PairFilter(),
    progress: Progress | None = None,
) -> list[PairResult]:
    """Every kept pair with every method; pair-major, so a cut run has all methods per pair."""
    todo = pairs(items, pair_filter)
    total = len(todo) * len(methods)
    results = []
    for o, i in todo:
        for method in methods:
            results.append(run_case(method, items[o], items[i]))
            if progress is not None:
                progress(len(results), total, method.name)
    return results
