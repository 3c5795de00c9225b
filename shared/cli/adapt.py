"""``pbd adapt DEMO --scene SCENE``: adapt a demonstration to a new scene.

The result is a ``pbd.demonstration/1`` document with ``stats`` (docs/formats.md), written to
``-o OUT`` or stdout; it can be adapted again.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from shared.engine.adapt import Method, adapt
from shared.engine.errors import (
    EngineError,
    InvalidDemonstration,
    InvalidParameters,
    InvalidScene,
    UnknownReference,
)
from shared.engine.model import AdaptationResult, Demonstration, Scene
from shared.engine.params import FORCE_LAWS, PSI_FROMS, EngineParams
from shared.formats import (
    FormatError,
    dumps_result,
    read_csv_demonstration,
    read_demonstration,
    read_scene,
)

from .console import UsageError, emit, warn
from .registry import Command
from .values import non_negative_float, positive_float, positive_int

_DEFAULTS = EngineParams()


def configure(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``pbd adapt``."""
    parser.add_argument(
        "demo",
        metavar="DEMO",
        help="the demonstration: a pbd.demonstration/1 .json file (an adapted result will do), "
        "or a trajectory .csv with --references",
    )
    parser.add_argument(
        "--scene", required=True, metavar="SCENE", help="the new situation: a pbd.scene/1 file"
    )
    parser.add_argument(
        "--references",
        metavar="FILE",
        help='with a .csv DEMO: the references seen while recording, {"references": [...]}',
    )
    parser.add_argument(
        "-o", "--output", metavar="OUT", help="write the result to OUT (default: stdout)"
    )
    parser.add_argument(
        "--dmax",
        type=positive_float,
        metavar="M",
        help="link range d_max [m] (default: 2·s_max, twice the largest bounding-sphere diameter)",
    )
    parser.add_argument(
        "--dstart",
        type=positive_float,
        metavar="M",
        help="range [m] of the robot start's link to the first samples "
        f"(default: {_DEFAULTS.d_start})",
    )
    parser.add_argument(
        "--kbend",
        type=non_negative_float,
        metavar="K",
        help="gain of the bending terms, second differences "
        f"(default: {_DEFAULTS.k_bend:g}; 0: none)",
    )
    parser.add_argument(
        "--psi-from",
        choices=PSI_FROMS,
        help=f"where a reference link's distance is measured from (default: {_DEFAULTS.psi_from})",
    )
    parser.add_argument(
        "--law",
        choices=FORCE_LAWS,
        help=f"force and torque law of the links (default: {_DEFAULTS.law})",
    )
    parser.add_argument(
        "--max-steps",
        type=positive_int,
        metavar="N",
        help=f"step budget of the simulation (default: {_DEFAULTS.max_steps})",
    )
    parser.add_argument(
        "--eps",
        type=non_negative_float,
        metavar="E",
        help=f"stop when the kinetic energy is below E [J] (default: {_DEFAULTS.eps:g})",
    )
    parser.add_argument(
        "--tol",
        type=positive_float,
        metavar="D",
        help="... and the estimated distance to equilibrium below D [m, rad] "
        f"(default: {_DEFAULTS.tol:g})",
    )
    parser.add_argument(
        "--method",
        choices=("simulate", "solve"),
        help="simulate: the paper's RK4 particle simulation; solve: the same rest state by "
        "Newton's method, in milliseconds (default: solve for the linear law, simulate for the "
        "paper's law, which only the simulation supports)",
    )
    parser.add_argument(
        "--timing",
        action="store_true",
        help="print the adaptation's own time on stderr (it is also the result's stats.seconds)",
    )


def _params(args: argparse.Namespace) -> EngineParams:
    try:
        return EngineParams.given(
            d_max=args.dmax,
            d_start=args.dstart,
            k_bend=args.kbend,
            psi_from=args.psi_from,
            law=args.law,
            max_steps=args.max_steps,
            eps=args.eps,
            tol=args.tol,
        )
    except InvalidParameters as exc:
        raise UsageError(f"parameters: {exc}") from exc


def _load_demonstration(args: argparse.Namespace) -> Demonstration:
    if Path(args.demo).suffix.lower() == ".csv":
        if args.references is None:
            raise UsageError(
                f"{args.demo}: --references: a .csv demonstration needs a references file"
            )
        return read_csv_demonstration(args.demo, args.references)
    if args.references is not None:
        raise UsageError(f"--references: only used with a .csv demonstration, not {args.demo}")
    return read_demonstration(args.demo)


def missing_references(demo: Demonstration, scene: Scene, scene_source: str) -> list[str]:
    """The demonstration's references that ``scene`` leaves out (they keep their poses).

    A scene reference the demonstration does not know is an error, raised here with its place
    in the scene file rather than later by the engine without one.
    """
    known = [r.id for r in demo.references]
    for index, ref_id in enumerate(scene.references):
        if ref_id not in known:
            raise FormatError(
                scene_source, f"references[{index}].id", str(UnknownReference(ref_id, known))
            )
    return [ref_id for ref_id in known if ref_id not in scene.references]


def _check_output(output: str) -> None:
    # Fail before a long adaptation, not after it.
    parent = Path(output).parent
    if not parent.is_dir():
        raise FormatError(output, "file", f"cannot write: no directory {str(parent)!r}")


def _adapt(
    args: argparse.Namespace, demo: Demonstration, scene: Scene, method: Method
) -> AdaptationResult:
    params = _params(args)
    try:
        return adapt(demo, scene, params, method=method)
    except UnknownReference as exc:
        index = list(scene.references).index(exc.ref_id) if exc.ref_id in scene.references else None
        field = "references" if index is None else f"references[{index}].id"
        raise FormatError(args.scene, field, str(exc)) from exc
    except InvalidScene as exc:
        raise FormatError(args.scene, None, str(exc)) from exc
    except InvalidDemonstration as exc:
        raise FormatError(args.demo, None, str(exc)) from exc
    except InvalidParameters as exc:
        raise UsageError(f"parameters: {exc}") from exc
    except EngineError as exc:
        raise UsageError(str(exc)) from exc


def run(args: argparse.Namespace) -> int:
    """Read, check, adapt, write; warnings for what the user may not expect."""
    demo = _load_demonstration(args)
    scene = read_scene(args.scene)
    missing = missing_references(demo, scene, args.scene)
    _params(args)  # report a bad option before any warning about the files
    to_stdout = args.output is None or args.output == "-"
    if not to_stdout:
        _check_output(args.output)
    for ref_id in missing:
        warn(f"{args.scene}: references: no {ref_id!r}; it keeps its demonstrated pose")
    params = _params(args)
    method: Method = args.method or ("solve" if params.law == "linear" else "simulate")
    result = _adapt(args, demo, scene, method)
    stats = result.stats
    if not stats.converged:
        # The two quantities the stop criterion compares, each with its bound.
        warn(
            f"not converged after {stats.iterations} steps: distance to equilibrium "
            f"{stats.distance:.3g} (--tol {params.tol:g}), kinetic energy {stats.energy:.3g} J "
            f"(--eps {params.eps:g}); the result is written anyway, try --max-steps"
        )
    if args.timing:
        what = "Newton iterations" if method == "solve" else "RK4 steps"
        print(
            f"pbd: adapted {result.demonstration.n} samples by {method} in "
            f"{stats.seconds * 1e3:.2f} ms ({stats.iterations} {what})",
            file=sys.stderr,
        )
    text = dumps_result(result)
    emit(text, args.output)
    return 0


COMMAND = Command(
    name="adapt",
    configure=configure,
    run=run,
)
