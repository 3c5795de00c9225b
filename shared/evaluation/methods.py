"""The methods compared in Experiment 1 (Section IV-A), by name: the particle engine and baselines.

A method reproduces an output demonstration in an input's situation:
``reproduce(output_demo, input_scene) -> (n, 3) positions [m]``. :data:`METHOD_NAMES` lists them;
:func:`build_method` makes one with its options. ``particles`` is the engine of Section III
(:func:`shared.engine.adapt.adapt`); the others are in :mod:`.baselines`.

The engine reaches its equilibrium by the RK4 simulation of the paper (``simulate``) or by the
direct solver (``solve``, the default here: the same rest state in milliseconds).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from shared.engine.adapt import METHODS as ENGINE_METHODS
from shared.engine.adapt import Method as EngineMethod
from shared.engine.adapt import adapt
from shared.engine.model import AdaptationStats, Demonstration, Scene
from shared.engine.params import EngineParams
from shared.engine.preprocess import duplicate_free_indices

from . import baselines

Array = NDArray[np.float64]
Reproduce = Callable[[Demonstration, Scene], Array]

#: The methods, in the order tables list them.
METHOD_NAMES: tuple[str, ...] = ("particles", "identity", "rigid", "dmp", "laplacian")


@dataclass
class EngineLog:
    """The engine's statistics of the last adaptation (convergence is worth reporting per pair)."""

    last: AdaptationStats | None = None


@dataclass(frozen=True)
class MethodOptions:
    """Options of the methods.

    Attributes:
        engine_params: parameters of the particle engine (None: the engine's defaults).
        engine_method: ``"simulate"`` or ``"solve"``; None: :data:`DEFAULT_ENGINE_METHOD`.
        d_max: link range [m] of the Laplacian baseline's object constraints; None: as the
            engine (``engine_params.d_max``, else 2·s_max).
    """

    engine_params: EngineParams | None = None
    engine_method: EngineMethod | None = None
    d_max: float | None = None


@dataclass(frozen=True)
class Method:
    """A named method ready to run, with the parameters it runs with (for ``params.json``)."""

    name: str
    reproduce: Reproduce
    parameters: dict[str, Any]
    engine_log: EngineLog | None = field(default=None, compare=False)


#: The engine method used unless one is asked for: the direct solver, milliseconds per
#: adaptation, the same rest state as the RK4 simulation (tests/unit/engine/test_equilibrium.py).
DEFAULT_ENGINE_METHOD: EngineMethod = "solve"


def per_sample(demo: Demonstration, adapted: Array, min_distance: float) -> Array:
    """Adapted positions [m] back on every sample of ``demo``.

    The engine drops neighbouring samples at zero distance before linking (IV-A). A dropped
    sample was where its predecessor was, so it takes the adapted position of the last kept
    sample before it: playback then returns the demonstration exactly, with its timing, instead
    of a shorter trajectory that the metrics would have to stretch.
    """
    if adapted.shape[0] == demo.n:
        return adapted
    keep = duplicate_free_indices(demo, min_distance)
    if keep.size != adapted.shape[0]:
        return adapted  # the engine filtered differently; the metrics resample
    owner = np.searchsorted(keep, np.arange(demo.n), side="right") - 1
    result: Array = adapted[owner]
    return result


def _particles(options: MethodOptions) -> Method:
    params = options.engine_params or EngineParams()
    chosen: EngineMethod = options.engine_method or DEFAULT_ENGINE_METHOD
    if chosen not in ENGINE_METHODS:
        raise ValueError(f"engine method {chosen!r}: choose one of {', '.join(ENGINE_METHODS)}")
    log = EngineLog()

    def reproduce(demo: Demonstration, scene: Scene) -> Array:
        result = adapt(demo, scene, params, method=chosen)
        log.last = result.stats
        positions = result.demonstration.poses[:, :3]
        return per_sample(demo, positions, params.min_sample_distance)

    parameters: dict[str, Any] = {"engine_method": chosen, **_params_dict(params)}
    return Method("particles", reproduce, parameters, log)


def _params_dict(params: EngineParams) -> dict[str, Any]:
    return {name: getattr(params, name) for name in params.__dataclass_fields__}


def _laplacian(options: MethodOptions) -> Method:
    d_max = options.d_max
    if d_max is None and options.engine_params is not None:
        d_max = options.engine_params.d_max

    def reproduce(demo: Demonstration, scene: Scene) -> Array:
        return baselines.laplacian(demo, scene, d_max=d_max)

    parameters = {"d_max": d_max, "weight": baselines.LAPLACIAN_WEIGHT}
    return Method("laplacian", reproduce, parameters)


def _simple(name: str, reproduce: Reproduce, **parameters: Any) -> Callable[..., Method]:
    """A factory for a method without options."""
    return lambda options: Method(name, reproduce, dict(parameters))


_FACTORIES: dict[str, Callable[[MethodOptions], Method]] = {
    "particles": _particles,
    "identity": _simple("identity", baselines.identity),
    "rigid": _simple("rigid", baselines.rigid),
    "dmp": _simple("dmp", baselines.dmp, n_weights_per_dim=baselines.DMP_WEIGHTS_PER_DIM),
    "laplacian": _laplacian,
}


def build_method(name: str, options: MethodOptions | None = None) -> Method:
    """The method called ``name`` (one of :data:`METHOD_NAMES`) with ``options``.

    Raises:
        ValueError: an unknown name, or an engine method this engine does not have.
    """
    if name not in _FACTORIES:
        raise ValueError(f"unknown method {name!r} (known: {', '.join(METHOD_NAMES)})")
    return _FACTORIES[name](options or MethodOptions())
