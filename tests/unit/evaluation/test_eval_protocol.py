"""The pairing of Experiment 1 (IV-A): which pairs, how a case is set up, what is recorded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from shared.engine.model import Demonstration, Reference, Scene
from shared.evaluation.methods import Method, build_method
from shared.evaluation.protocol import (
    Item,
    PairFilter,
    limit_per_group,
    pair_case,
    pairs,
    run_protocol,
)

DOWN = [1.0, 0.0, 0.0, 0.0]


def line_demo(name: str, x0: float, refs: list[Reference]) -> Demonstration:
    """A 12-sample line along x from ``x0``, tool down."""
    n = 12
    p = np.stack((x0 + 0.02 * np.arange(n), np.zeros(n), np.full(n, 0.2)), axis=1, dtype=np.float64)
    poses = np.concatenate((p, np.tile(DOWN, (n, 1))), axis=1)
    return Demonstration(name, np.linspace(0.0, 0.01 * (n - 1), n), poses, tuple(refs))


def ref(ref_id: str, x: float) -> Reference:
    return Reference(ref_id, np.array([x, 0.0, 0.05, 0.0, 0.0, 0.0, 1.0]), 0.04)


def items() -> list[Item]:
    """Six demonstrations: groups A, A, B, B, B, C; users 1, 2, 1, 2, 1, 2."""
    groups, users = "AABBBC", "121212"
    return [
        Item(line_demo(f"d{k}", 0.3 + 0.01 * k, [ref("target", 0.55 + 0.01 * k)]), g, f"u{u}")
        for k, (g, u) in enumerate(zip(groups, users, strict=True))
    ]


def test_all_ordered_pairs_with_self_pairs() -> None:
    got = pairs(items())
    assert len(got) == 36
    assert (2, 2) in got
    assert (1, 4) in got and (4, 1) in got


def test_within_user_and_across_groups() -> None:
    data = items()
    within = pairs(data, PairFilter(within_user=True))
    assert len(within) == 3 * 3 + 3 * 3
    assert all(data[o].user == data[i].user for o, i in within)
    across = pairs(data, PairFilter(across_groups=True))
    assert len(across) == 36 - (4 + 9 + 1)
    assert all(data[o].group != data[i].group for o, i in across)
    both = pairs(data, PairFilter(within_user=True, across_groups=True))
    assert set(both) == set(within) & set(across)


def test_within_user_needs_user_labels() -> None:
    unlabelled = [Item(i.demo, i.group) for i in items()]
    with pytest.raises(ValueError, match="no user labels"):
        pairs(unlabelled, PairFilter(within_user=True))


def test_limit_per_group_keeps_the_first_of_each_group_in_order() -> None:
    kept = limit_per_group(items(), 2)
    assert [i.demo.name for i in kept] == ["d0", "d1", "d2", "d3", "d5"]
    assert [i.demo.name for i in limit_per_group(items(), None)] == [f"d{k}" for k in range(6)]


def test_pair_case_uses_the_input_start_and_references() -> None:
    out = line_demo("out", 0.3, [ref("target", 0.55)])
    inp = line_demo("in", 0.25, [ref("target", 0.6)])
    demo, scene = pair_case(out, inp)
    assert demo is out
    assert isinstance(scene, Scene)
    assert scene.robot_start is not None
    np.testing.assert_array_equal(scene.robot_start, inp.poses[0])
    np.testing.assert_array_equal(scene.references["target"].pose, inp.references[0].pose)
    assert scene.obstacles == ()


def test_pair_case_turns_unknown_input_references_into_obstacles() -> None:
    out = line_demo("S1-like", 0.3, [ref("target", 0.55)])
    inp = line_demo("S5-like", 0.3, [ref("target", 0.6), ref("obstacle", 0.45)])
    demo, scene = pair_case(out, inp)
    assert list(scene.references) == ["target"]
    assert [o.id for o in scene.obstacles] == ["obstacle"]
    # ... and drops output references the input does not have.
    demo, scene = pair_case(inp, out)
    assert [r.id for r in demo.references] == ["target"]
    assert scene.obstacles == ()


def test_run_protocol_records_every_case_and_reports_progress() -> None:
    data = items()[:3]
    methods = [build_method("identity"), build_method("rigid")]
    calls: list[tuple[int, int, str]] = []
    results = run_protocol(data, methods, progress=lambda d, t, m: calls.append((d, t, m)))
    assert len(results) == 9 * 2
    assert calls[-1] == (18, 18, "rigid")
    first = results[0]
    assert (first.method, first.output, first.input) == ("identity", "d0", "d0")
    assert first.is_self and first.msd == 0.0 and first.r2 == pytest.approx(1.0)
    assert first.seconds >= 0.0
    assert first.converged is None and first.iterations is None
    assert {r.output_group for r in results} == {"A", "B"}


def test_a_failing_case_is_recorded_not_raised() -> None:
    def still(demo: Demonstration, scene: Scene) -> np.ndarray:
        return np.zeros((demo.n, 3))  # never moves: R² is 0/0

    data = items()[:2]
    results = run_protocol(data, [Method("still", still, {})])
    assert len(results) == 4
    assert all(math.isnan(r.r2) for r in results)
    assert all("ValueError" in r.error for r in results)


def test_particles_cases_record_convergence() -> None:
    data = items()[:1]
    (result,) = run_protocol(data, [build_method("particles")])
    assert result.converged is True
    assert isinstance(result.iterations, int)
    assert result.msd < 1e-12
