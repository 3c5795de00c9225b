"""The hub's access control lets every process of deploy/services.yaml do what it declares.

Evaluates deploy/zenoh/hub-secure.json5's rules the way Zenoh does (default deny; a message is
allowed when a rule of a policy of the sender's subject allows it on an including key
expression) for every publication, queryable, query and liveliness token of the manifest, and
checks that an identity is refused what only another one declares (so the test can fail both
ways). ``pbd`` and the launcher are the ``operator``.
"""

from __future__ import annotations

import json
from typing import Any

import pytest
import zenoh

from services.launcher.manifest import DEFAULT_MANIFEST, load_manifest
from shared.contract.session import DEPLOY_ZENOH

PREFIX = "pbd"


def _acl() -> dict[str, Any]:
    config = zenoh.Config.from_file(str(DEPLOY_ZENOH / "hub-secure.json5"))
    acl: dict[str, Any] = json.loads(config.get_json("access_control"))
    return acl


def allowed(identity: str, message: str, key: str) -> bool:
    """Whether the hub lets ``identity`` send ``message`` (an ACL message kind) on ``key``."""
    acl = _acl()
    subjects = {s["id"] for s in acl["subjects"] if identity in s.get("cert_common_names", [])}
    rules = {r["id"]: r for r in acl["rules"]}
    for policy in acl["policies"]:
        if not subjects & set(policy["subjects"]):
            continue
        for rule in (rules[r] for r in policy["rules"]):
            if (
                rule["permission"] == "allow"
                and "ingress" in rule["flows"]
                and message in rule["messages"]
                and any(zenoh.KeyExpr(k).includes(zenoh.KeyExpr(key)) for k in rule["key_exprs"])
            ):
                return True
    return bool(acl["default_permission"] == "allow")


def _needs() -> list[tuple[str, str, str]]:
    """(identity, message, key) for everything the manifest's processes send."""
    manifest = load_manifest(DEFAULT_MANIFEST)
    needs = []
    for proc in (*manifest.services, *manifest.tools):
        who = "operator" if proc.module is None else proc.name
        needs += [(who, "put", f"{PREFIX}/{k}") for k in proc.publishes]
        needs += [(who, "query", f"{PREFIX}/{k}") for k in proc.queries]
        for key in proc.queryables:
            needs += [
                (who, "declare_queryable", f"{PREFIX}/{key}"),
                (who, "reply", f"{PREFIX}/{key}"),
            ]
        needs += [(who, "declare_subscriber", f"{PREFIX}/{k}") for k in proc.subscribes]
        if proc.module is not None:
            needs.append((who, "liveliness_token", f"{PREFIX}/alive/{proc.name}"))
    return needs


@pytest.mark.parametrize(("identity", "message", "key"), _needs())
def test_every_declared_message_is_allowed(identity: str, message: str, key: str) -> None:
    assert allowed(identity, message, key), f"{identity} may not {message} on {key}"


def test_what_one_identity_declares_the_others_may_not_do() -> None:
    needs = _needs()
    exclusive = {
        ("put", f"{PREFIX}/engine/trajectory"),
        ("put", f"{PREFIX}/robot/command"),
        ("put", f"{PREFIX}/robot/state"),
        ("query", f"{PREFIX}/demostore/put"),
        ("liveliness_token", f"{PREFIX}/alive/engine"),
        ("declare_queryable", f"{PREFIX}/demostore/delete"),
    }
    for message, key in exclusive:
        owners = {who for who, m, k in needs if (m, k) == (message, key)}
        assert len(owners) == 1, (message, key, owners)
        for other in {"demostore", "engine", "perception", "robot", "operator"} - owners:
            assert not allowed(other, message, key), f"{other} may {message} on {key}"
    assert not allowed("stranger", "declare_subscriber", f"{PREFIX}/scene/update")
