"""One role's identity on disk, and the error of the security package (no cryptography here:
every service imports this to open its session, and only ``pbd secure init`` makes keys)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from shared.errors import PbdError

#: The files of an identity's directory.
CA_CERT, CERT, KEY = "ca.pem", "cert.pem", "key.pem"


class SecurityError(PbdError):
    """Identities that cannot be made or used; the message says what to do."""


@dataclass(frozen=True)
class Identity:
    """Where one role's files are: ``dir/ca.pem`` (the CA to trust), ``cert.pem``, ``key.pem``."""

    dir: Path

    @property
    def ca(self) -> Path:
        """The certificate of the authority that signed every identity of the system."""
        return self.dir / CA_CERT

    @property
    def cert(self) -> Path:
        """This role's certificate (PEM)."""
        return self.dir / CERT

    @property
    def key(self) -> Path:
        """This role's private key (PEM, mode 0600)."""
        return self.dir / KEY

    def check(self) -> Identity:
        """Self, once all three files exist; else :class:`SecurityError` naming the missing one."""
        for path in (self.ca, self.cert, self.key):
            if not path.is_file():
                raise SecurityError(
                    f"identity {self.dir}: no {path.name} (make one with pbd secure init)"
                )
        return self
