"""The oriented-particle adaptation engine (the paper's Section III), a pure library: no I/O."""

from .adapt import adapt
from .errors import (
    EngineError,
    InvalidDemonstration,
    InvalidParameters,
    InvalidScene,
    UnknownReference,
)
from .model import AdaptationResult, AdaptationStats, Demonstration, Reference, Scene
from .params import EngineParams
from .simulation import ParticleSimulation

__all__ = [
    "AdaptationResult",
    "AdaptationStats",
    "Demonstration",
    "EngineError",
    "EngineParams",
    "InvalidDemonstration",
    "InvalidParameters",
    "InvalidScene",
    "ParticleSimulation",
    "Reference",
    "Scene",
    "UnknownReference",
    "adapt",
]
