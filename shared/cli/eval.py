"""``pbd eval synthetic|rail|experiment2``: the paper's Experiments 1 and 2 (Section IV-A).

``synthetic`` and ``rail`` run Experiment 1 with baselines; ``experiment2`` runs the qualitative
tasks T2–T4 (:mod:`shared.evaluation.experiment2`) and writes their figures.

Every ordered pair (input, output) of demonstrations: the output is adapted to the input's
references and start pose and compared with the input's trajectory by MSD and R²
(:mod:`shared.evaluation.protocol`). Results go to a folder (:mod:`shared.evaluation.report`);
a progress bar goes to stderr, a short summary to stdout.

Examples::

    pbd eval synthetic --per-series 4 --seed 0 -o out/synthetic
    pbd eval rail --data data/rail --task REACHING --within-user -o out/rail
    pbd eval experiment2 -o out/experiment2 --record
"""

from __future__ import annotations

import argparse
import datetime
import platform
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from shared.engine.errors import InvalidParameters
from shared.engine.params import PSI_FROMS, EngineParams
from shared.evaluation.methods import (
    DEFAULT_ENGINE_METHOD,
    METHOD_NAMES,
    Method,
    MethodOptions,
    build_method,
)
from shared.evaluation.progress import ProgressBar
from shared.evaluation.protocol import (
    Item,
    PairFilter,
    PairResult,
    limit_per_group,
    pairs,
    run_protocol,
)
from shared.evaluation.report import write_json, write_report
from shared.evaluation.worst import draw_worst, worse_than_identity

from .console import UsageError, warn
from .registry import Command
from .values import non_negative_float, positive_float, positive_int

_VERSIONED = ("numpy", "scipy", "movement_primitives", "matplotlib")


def _common(parser: argparse.ArgumentParser, default_output: str) -> None:
    parser.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        default=default_output,
        help=f"folder for the results (default: {default_output})",
    )
    parser.add_argument(
        "--methods",
        nargs="+",
        choices=METHOD_NAMES,
        default=list(METHOD_NAMES),
        metavar="METHOD",
        help=f"methods to compare, of {', '.join(METHOD_NAMES)} (default: all)",
    )
    parser.add_argument(
        "--engine-method",
        choices=("simulate", "solve"),
        help="how the particle engine reaches equilibrium: the paper's RK4 simulation or the "
        f"direct solver (default: {DEFAULT_ENGINE_METHOD})",
    )
    parser.add_argument(
        "--across-groups",
        action="store_true",
        help="only pairs whose demonstrations are in different groups (no self-pairs)",
    )
    parser.add_argument(
        "--dmax", type=positive_float, metavar="M", help="link range d_max [m] (engine, laplacian)"
    )
    parser.add_argument(
        "--dstart",
        type=positive_float,
        metavar="M",
        help="range [m] of the engine's link from the robot start to the first samples",
    )
    parser.add_argument(
        "--kbend",
        type=non_negative_float,
        metavar="K",
        help="gain of the engine's bending terms (second differences; 0: none)",
    )
    parser.add_argument(
        "--psi-from",
        choices=PSI_FROMS,
        help="where the engine measures a reference link's distance from",
    )
    parser.add_argument(
        "--psi-power",
        type=positive_float,
        metavar="P",
        help="exponent of the engine's reference weights ψ",
    )
    parser.add_argument(
        "--kref", type=positive_float, metavar="K", help="gain of the engine's reference links"
    )
    parser.add_argument(
        "--max-steps",
        type=positive_int,
        metavar="N",
        help="step budget of the engine's simulation",
    )
    parser.add_argument(
        "--worst",
        type=positive_int,
        metavar="K",
        help="draw the K worst pairs of each method (worst_<method>_<k>.png)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd eval``: one sub-subcommand per data source."""
    sub = parser.add_subparsers(
        dest="source", metavar="SOURCE", required=True, parser_class=type(parser)
    )
    synthetic = sub.add_parser(
        "synthetic",
        help="the synthetic grasping series S1-S5 (shared.evaluation.synthetic)",
        description="Experiment 1 on the synthetic series S1-S5; groups are the series.",
    )
    synthetic.add_argument(
        "--per-series",
        "--per-group",
        dest="per_series",
        type=positive_int,
        default=20,
        metavar="N",
        help="demonstrations per series (default: 20, as the paper)",
    )
    synthetic.add_argument(
        "--seed", type=int, default=0, metavar="S", help="seed of the generator (default: 0)"
    )
    _common(synthetic, "eval-synthetic")
    rail = sub.add_parser(
        "rail",
        help="a task of the RAIL benchmark (shared.evaluation.rail)",
        description="Experiment 1 on RAIL demonstrations; groups are the object positions.",
    )
    rail.add_argument("--data", required=True, metavar="DIR", help="the RAIL folder")
    rail.add_argument("--task", required=True, metavar="TASK", help="task folder, e.g. REACHING")
    rail.add_argument(
        "--within-user", action="store_true", help="only pairs of demonstrations by the same user"
    )
    rail.add_argument(
        "--per-group",
        type=positive_int,
        metavar="N",
        help="first N demonstrations of each object position (default: all)",
    )
    rail.add_argument(
        "--users", type=positive_int, nargs="+", metavar="U", help="only these users' files"
    )
    rail.add_argument(
        "--keep-repeats",
        action="store_true",
        help="keep samples repeating the previous pose (default: drop them, as the paper's "
        "zero-distance filter, IV-A)",
    )
    _common(rail, "eval-rail")
    experiment2 = sub.add_parser(
        "experiment2",
        help="the qualitative tasks T2-T4 (shared.evaluation.experiment2)",
        description="Experiment 2: bow and arrowhead (T2), ironing (T3), obstacle (T4); "
        "3-D figures, numbers in experiment2.json, optionally Rerun recordings.",
    )
    experiment2.add_argument(
        "-o",
        "--output",
        metavar="DIR",
        default="eval-experiment2",
        help="folder for figures and numbers (default: eval-experiment2)",
    )
    experiment2.add_argument(
        "--record",
        action="store_true",
        help="also write DIR/rerun/<task>.rrd: the RK4 relaxation of every run, replayable",
    )
    experiment2.add_argument(
        "--every",
        type=positive_int,
        default=10,
        metavar="K",
        help="with --record, log every K-th iteration (default: 10)",
    )
    experiment2.add_argument(
        "--samples",
        type=positive_int,
        default=300,
        metavar="N",
        help="samples of the T2/T4 demonstration, T3 has 4N/3 (default: 300; at least 60)",
    )
    experiment2.add_argument(
        "--engine-method",
        choices=("simulate", "solve"),
        default="simulate",
        help="how T2 and T3 reach equilibrium (default: simulate, the paper's RK4; T4 is always "
        "simulated)",
    )


def _synthetic_items(args: argparse.Namespace) -> list[Item]:
    from shared.evaluation.synthetic import SERIES, generate_series

    return [Item(d, s) for s in SERIES for d in generate_series(s, args.per_series, args.seed)]


def _rail_items(args: argparse.Namespace) -> list[Item]:
    from shared.evaluation.rail import RailFormatError, load_task

    data = Path(args.data)
    if not data.is_dir():
        raise UsageError(f"{args.data}: --data: no such directory")
    if not (data / args.task).is_dir():
        tasks = sorted(p.name for p in data.iterdir() if p.is_dir())
        raise UsageError(f"{data / args.task}: --task: no such task (found: {', '.join(tasks)})")
    try:
        demos = load_task(data, args.task, drop_repeats=not args.keep_repeats)
    except (FileNotFoundError, RailFormatError) as exc:
        raise UsageError(str(exc)) from exc
    if args.users:
        demos = [d for d in demos if d.user in set(args.users)]
        if not demos:
            raise UsageError(f"--users: no demonstrations of users {args.users} in {args.task}")
    items = [Item(d.demonstration, f"obj{d.group}", f"u{d.user}") for d in demos]
    return limit_per_group(items, args.per_group)


def _methods(args: argparse.Namespace) -> list[Method]:
    engine_method = args.engine_method
    try:
        params = EngineParams.given(
            d_max=args.dmax,
            d_start=args.dstart,
            k_bend=args.kbend,
            psi_from=args.psi_from,
            psi_power=args.psi_power,
            k_ref=args.kref,
            max_steps=args.max_steps,
        )
    except InvalidParameters as exc:
        raise UsageError(f"parameters: {exc}") from exc
    chosen = MethodOptions(engine_params=params, engine_method=engine_method, d_max=args.dmax)
    names = list(dict.fromkeys(args.methods))  # in the given order, each once
    return [build_method(name, chosen) for name in names]


def _prepare_output(output: str) -> Path:
    folder = Path(output)
    if folder.exists() and not folder.is_dir():
        raise UsageError(f"{output}: -o: exists and is not a directory")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{output}: -o: cannot create the folder ({exc.strerror})") from exc
    return folder


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _VERSIONED:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _parameters(
    args: argparse.Namespace, methods: list[Method], items: list[Item]
) -> dict[str, Any]:
    options = {k: v for k, v in vars(args).items() if k not in ("run", "command")}
    return {
        "options": options,
        "started_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "default_engine_method": DEFAULT_ENGINE_METHOD,
        "methods": {m.name: m.parameters for m in methods},
        "demonstrations": len(items),
        "groups": {g: sum(1 for i in items if i.group == g) for g in _groups(items)},
        "versions": _versions(),
    }


def _groups(items: list[Item]) -> list[str]:
    return list(dict.fromkeys(item.group for item in items))


def _run_experiment2(args: argparse.Namespace) -> int:
    from shared.evaluation.experiment2 import run_experiment2

    if args.samples < 60:  # T3's generator needs 80 samples: 4/3 of 60
        raise UsageError(f"--samples: at least 60, got {args.samples}")
    folder = _prepare_output(args.output)
    summary = run_experiment2(folder, args.samples, args.record, args.every, args.engine_method)
    for d_max, t2 in summary["T2"].items():
        print(
            f"T2 d_max {d_max} m: {t2['iterations']} iterations ({t2['method']}), arrowhead "
            f"error {t2['arrowhead_position_error_m'] * 1e3:.2g} mm, "
            f"{t2['arrowhead_orientation_error_deg']:.2g} deg in the target's frame"
        )
    t3 = summary["T3"]
    print(
        f"T3: {t3['iterations']} iterations, strokes error "
        f"{t3['strokes_position_error_m'] * 1e3:.2g} mm in the board's frame, grasp/release "
        f"{max(t3['grasp_position_error_m'], t3['release_position_error_m']) * 1e3:.2g} mm in "
        f"the iron's frame, gripper with its samples: {t3['gripper_unchanged']}"
    )
    t4 = summary["T4"]
    print(
        f"T4: {t4['iterations_with_obstacle']} iterations, smallest clearance "
        f"{t4['min_clearance_during_m'] * 100:.2f} cm during, "
        f"{t4['min_clearance_at_rest_m'] * 100:.2f} cm at rest"
    )
    print(f"results in {folder}")
    return 0


def run(args: argparse.Namespace) -> int:
    """Load, check options and output folder, run the protocol, write the folder, summarise."""
    if args.source == "experiment2":
        return _run_experiment2(args)
    methods = _methods(args)
    items = _synthetic_items(args) if args.source == "synthetic" else _rail_items(args)
    pair_filter = PairFilter(
        within_user=bool(getattr(args, "within_user", False)), across_groups=args.across_groups
    )
    if not pairs(items, pair_filter):
        raise UsageError("no pairs to evaluate with these options")
    folder = _prepare_output(args.output)
    parameters = _parameters(args, methods, items)
    t0 = time.perf_counter()
    progress = None if args.quiet else ProgressBar()
    results = run_protocol(items, methods, pair_filter, progress)
    parameters["wall_seconds"] = time.perf_counter() - t0
    summaries = write_report(folder, results, [m.name for m in methods], _groups(items), parameters)
    if args.worst:
        draw_worst(folder, items, methods, results, args.worst)
    for name, summary in summaries.items():
        if summary["failed"]:
            warn(f"{name}: {summary['failed']} of {summary['pairs']} cases failed (see pairs.csv)")
        if summary["not_converged"]:
            warn(f"{name}: {summary['not_converged']} adaptations did not converge")
        print(_one_line(summary))
    _report_identity(folder, results, [m.name for m in methods])
    print(f"results in {folder}")
    return 0


def _report_identity(folder: Path, results: list[PairResult], names: list[str]) -> None:
    """With the identity baseline in the run: the pairs where another method is more than 10 %
    worse than no adaptation, into ``worse_than_identity.json``, and one line per method."""
    if "identity" not in names:
        return
    report: dict[str, object] = {}
    for name in names:
        if name == "identity":
            continue
        worse = worse_than_identity(results, name)
        report[name] = [
            {"output": r.output, "input": r.input, "msd": r.msd, "r2": r.r2,
             "identity_msd": b.msd, "identity_r2": b.r2}
            for r, b in worse
        ]  # fmt: skip
        print(f"{name}: {len(worse)} pairs more than 10 % worse than identity (MSD or R²)")
    write_json(folder / "worse_than_identity.json", report)


def _one_line(summary: dict[str, object]) -> str:
    def num(key: str, fmt: str) -> str:
        value = summary[key]
        return format(value, fmt) if isinstance(value, float | int) else "n/a"

    return (
        f"{summary['method']}: {summary['pairs']} cases, off-diagonal R² "
        f"{num('off_diagonal_r2_min', '.3f')} to {num('off_diagonal_r2_max', '.3f')}, "
        f"cells R² > 0.9: {num('share_cells_r2_above_0.9', '.0%')}, "
        f"mean MSD {num('msd_mean', '.4g')} m, {num('seconds_mean', '.3g')} s per adaptation"
    )


COMMAND = Command(
    name="eval",
    configure=configure,
    run=run,
)
