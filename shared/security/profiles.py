"""The secure Zenoh profiles: which file, the identity's certificate paths, the topic prefix.

With an identity, ``shared.contract.session.load_config`` reads ``<profile>-secure.json5``
instead of ``<profile>.json5`` and calls :func:`apply_identity`, which fills in the TLS paths
(a router listens with its certificate, a client connects with it; both trust only the CA) and
refuses endpoints that are not ``tls/``. :func:`retarget_prefix` moves the hub's access control
from the ``pbd`` prefix of the file to the system's.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import zenoh

from .identity import Identity, SecurityError

#: The prefix the key expressions of deploy/zenoh/hub-secure.json5 are written under.
FILE_PREFIX = "pbd"

#: The parts of a config whose entries carry ``key_exprs`` or ``key_expr`` to retarget.
_KEYED = ("access_control/rules", "low_pass_filter", "downsampling")


def secure_profile(profile: str) -> str:
    """The secure counterpart of a profile name (``"hub"`` → ``"hub-secure"``)."""
    return f"{profile}-secure"


def check_tls_endpoints(endpoints: Sequence[str], what: str) -> None:
    """Raise :class:`SecurityError` unless every endpoint is ``tls/…``."""
    plain = [e for e in endpoints if not e.startswith("tls/")]
    if plain:
        raise SecurityError(
            f"{what} {plain[0]}: an identity speaks TLS only; use tls/{plain[0].partition('/')[2]}"
        )


def _endpoints(config: zenoh.Config, key: str) -> list[str]:
    value = json.loads(config.get_json(key))
    return [str(e) for e in value] if isinstance(value, list) else []


def apply_identity(config: zenoh.Config, identity: Identity) -> zenoh.Config:
    """Fill ``config``'s TLS section from ``identity`` (checked to exist) and check endpoints.

    A router presents its certificate when listening and when linking to another router; a
    client when connecting. Both verify the other side against the identity's CA only.
    """
    identity.check()
    mode = json.loads(config.get_json("mode"))
    tls: dict[str, Any] = {"root_ca_certificate": str(identity.ca)}
    tls["connect_private_key"] = str(identity.key)
    tls["connect_certificate"] = str(identity.cert)
    if mode == "router":
        tls["listen_private_key"] = str(identity.key)
        tls["listen_certificate"] = str(identity.cert)
        check_tls_endpoints(_endpoints(config, "listen/endpoints"), "listen endpoint")
    check_tls_endpoints(_endpoints(config, "connect/endpoints"), "hub endpoint")
    for key, value in tls.items():
        config.insert_json5(f"transport/link/tls/{key}", json.dumps(value))
    return config


def _retarget(key: str, prefix: str) -> str:
    head, _, rest = key.partition("/")
    return f"{prefix}/{rest}" if head == FILE_PREFIX and rest else key


def retarget_prefix(config: zenoh.Config, prefix: str) -> zenoh.Config:
    """Rewrite the key expressions of the access control, size and rate rules from
    :data:`FILE_PREFIX` to ``prefix`` (no change for ``"pbd"``)."""
    if prefix == FILE_PREFIX:
        return config
    for section in _KEYED:
        entries = json.loads(config.get_json(section))
        if not isinstance(entries, list):
            continue
        for entry in entries:
            if "key_exprs" in entry:
                entry["key_exprs"] = [_retarget(k, prefix) for k in entry["key_exprs"]]
            for rule in entry.get("rules", []):
                if isinstance(rule, dict) and "key_expr" in rule:
                    rule["key_expr"] = _retarget(rule["key_expr"], prefix)
        config.insert_json5(section, json.dumps(entries))
    return config
