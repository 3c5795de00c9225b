"""``pbd secure init``'s work: write a new CA and every role's identity into one directory.

Layout (every file mode 0600, every directory 0700)::

    DIR/ca.pem  DIR/ca.key         the authority (keep ca.key on the machine that signs)
    DIR/<role>/ca.pem cert.pem key.pem   one identity per role of :data:`ROLES`

A directory that already holds identities is refused unless ``force``: a new CA would lock out
every host that was given the old one.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from .authority import (
    CA_KEY,
    HUB_NAMES_DEFAULT,
    ROLES,
    make_authority,
    make_identity,
    pem_cert,
    pem_key,
    write_private,
)
from .identity import CA_CERT, Identity, SecurityError


def _existing(root: Path) -> list[Path]:
    candidates = [root / CA_CERT, root / CA_KEY, *(root / role for role in ROLES)]
    return [path for path in candidates if path.exists()]


def _make_dir(path: Path) -> None:
    path.mkdir(mode=0o700, parents=True, exist_ok=True)
    os.chmod(path, 0o700)


def init_identities(
    root: Path, hub_names: Sequence[str] = (), force: bool = False
) -> dict[str, Identity]:
    """Create the CA and one identity per role under ``root``; the identities by role.

    ``hub_names`` are the hub's host names or addresses other hosts connect to (besides
    :data:`HUB_NAMES_DEFAULT`, loopback). Raises :class:`SecurityError` when ``root`` holds
    identities already and ``force`` is not set, or cannot be written.
    """
    found = _existing(root)
    if found and not force:
        raise SecurityError(
            f"{root}: holds identities already ({found[0].name}); --force replaces them all"
        )
    try:
        _make_dir(root)
        ca_key, ca_cert = make_authority()
        write_private(root / CA_KEY, pem_key(ca_key))
        write_private(root / CA_CERT, pem_cert(ca_cert))
        identities: dict[str, Identity] = {}
        for role in ROLES:
            names = [*HUB_NAMES_DEFAULT, *hub_names] if role == "hub" else []
            key, cert = make_identity(role, ca_key, ca_cert, names)
            identity = Identity(root / role)
            _make_dir(identity.dir)
            write_private(identity.key, pem_key(key))
            write_private(identity.cert, pem_cert(cert))
            write_private(identity.ca, pem_cert(ca_cert))
            identities[role] = identity
    except OSError as exc:
        raise SecurityError(f"{root}: cannot write identities: {exc.strerror}") from None
    return identities
