"""Which trajectory is which: the digest of an adapted trajectory and the engine's lineage stamp.

The digest names a trajectory by its content: SHA-256 over the arrays the robot executes, in
this order, each as its shape then its C-ordered little-endian float64 bytes:

    b"pbd.trajectory_digest/1" | times | poses | gripper (or the byte b"-" without one)

where an array contributes ``b"<" + ",".join(shape) + b">"`` followed by its raw bytes. The
same bytes as the wire's raw arrays, so another language computes it without msgpack. Nothing
else enters it (not the times of publication, not the iteration count): two trajectories with
one digest move the arm the same way.

The lineage stamp. Each engine process draws a random ``session`` id when it starts and stamps
every distinct trajectory it publishes with:

- ``seq``: 1, 2, … per distinct trajectory of the session (republishing the same content keeps
  its number);
- ``parent``: the digest of the newest *converged* trajectory the session published for the
  same loaded demonstration before this one, ``""`` for the first ones after a load.

Two trajectories are of one lineage when they carry the same ``session`` and ``demo_name`` and
one is reached from the other by following ``parent`` links. Genuine converged trajectories of
a session form a single chain (each parent has at most one converged child), so two different
converged trajectories that name the same parent are a *fork*: someone else publishes in the
engine's name.
"""

from __future__ import annotations

import copy
import hashlib
import secrets
from collections.abc import Mapping

import numpy as np

from .messages import AdaptedTrajectory

DIGEST_TAG = b"pbd.trajectory_digest/1"
#: Hex characters of a digest printed for people (``pbd robot execute``, the robot's log).
PREFIX_CHARS = 12


def _update(h: hashlib._Hash, array: np.ndarray) -> None:
    h.update(b"<" + ",".join(str(int(n)) for n in array.shape).encode() + b">")
    h.update(np.ascontiguousarray(array, dtype="<f8").data)  # its buffer: no copy


def trajectory_digest(msg: AdaptedTrajectory) -> str:
    """The SHA-256 digest (64 hex characters) of ``msg``'s times, poses and gripper."""
    h = hashlib.sha256(DIGEST_TAG)
    _update(h, msg.times)
    _update(h, msg.poses)
    if msg.gripper is None:
        h.update(b"-")
    else:
        _update(h, msg.gripper)
    return h.hexdigest()


def short(digest: str | None) -> str:
    """The first :data:`PREFIX_CHARS` characters of ``digest`` ("none" without one)."""
    return "none" if not digest else digest[:PREFIX_CHARS]


def new_session() -> str:
    """A random engine session id (16 hex characters, 64 bits)."""
    return secrets.token_hex(8)


class LineageStamper:
    """Stamps the trajectories of one engine session (not thread-safe: the engine's lock)."""

    def __init__(self, session: str | None = None) -> None:
        self.session = new_session() if session is None else session
        self.seq = 0
        self._demo: object = None  # identity of the loaded demonstration the chain belongs to
        self._last: tuple[str, AdaptedTrajectory] | None = None  # (digest, stamped message)
        self._parent = ""  # digest of the newest converged trajectory since the load

    def stamp(self, msg: AdaptedTrajectory, demo: object) -> AdaptedTrajectory:
        """``msg`` with this session's ``session``, ``seq`` and ``parent``.

        ``demo`` identifies the loaded demonstration (any value compared with ``==``): a new
        one starts a new chain, so no motion is ever joined across a load.
        """
        if demo != self._demo:
            self._demo, self._parent, self._last = demo, "", None
        digest = trajectory_digest(msg)
        last = self._last
        if last is not None and last[0] == digest and last[1].converged == msg.converged:
            # The same trajectory again (a republication, a late joiner's query): same stamp.
            return _stamped(msg, self.session, last[1].seq, last[1].parent)
        self.seq += 1
        stamped = _stamped(msg, self.session, self.seq, self._parent)
        self._last = (digest, stamped)
        if msg.converged:
            self._parent = digest
        return stamped


def _stamped(
    msg: AdaptedTrajectory, session: str, seq: int | None, parent: str | None
) -> AdaptedTrajectory:
    # A shallow copy with the stamp set: its arrays are read-only and already checked, and the
    # stamp is valid by construction; dataclasses.replace would check every pose again
    # (0.4 ms for 300 samples, 3 ms for 10,000, up to 30 times a second).
    out = copy.copy(msg)
    for name, value in (("session", session), ("seq", seq), ("parent", parent)):
        object.__setattr__(out, name, value)
    return out


def lineage_gap(
    msg: AdaptedTrajectory,
    ancestor: AdaptedTrajectory,
    ancestor_digest: str,
    known: Mapping[str, AdaptedTrajectory],
) -> str | None:
    """Why ``msg`` is not a descendant of ``ancestor`` (None: it is).

    ``known`` maps digests to the converged trajectories the caller received: the ``parent``
    links from ``msg`` must reach ``ancestor_digest`` through them, within ``msg``'s session.
    """
    if ancestor.session is None:
        return "the running trajectory carries no lineage (an engine without lineage stamps)"
    if msg.session is None:
        return "it carries no lineage (no engine session)"
    if msg.session != ancestor.session:
        return f"another engine session ({msg.session}; the motion's is {ancestor.session})"
    if msg.demo_name != ancestor.demo_name:
        return f"another demonstration ({msg.demo_name!r}; the motion's is {ancestor.demo_name!r})"
    parent = msg.parent or ""
    for _ in range(len(known) + 1):  # a bound: a forged cycle of parents ends too
        if parent == ancestor_digest:
            return None
        node = known.get(parent)
        if not parent or node is None or node.session != msg.session:
            break
        parent = node.parent or ""
    return f"its parent chain does not reach the running trajectory ({short(ancestor_digest)})"


def fork_of(
    msg: AdaptedTrajectory, digest: str, known: Mapping[str, AdaptedTrajectory]
) -> str | None:
    """The digest of another converged trajectory in ``known`` that names the same parent in
    the same session as the converged ``msg`` (of digest ``digest``), or None: no fork."""
    if not msg.converged or msg.session is None or not msg.parent:
        return None
    for other_digest, other in known.items():
        if other_digest != digest and (other.session, other.parent) == (msg.session, msg.parent):
            return other_digest
    return None
