"""Making identities (pbd secure init) and the hub's refusal to listen exposed without TLS."""

from __future__ import annotations

import json
import stat
from pathlib import Path

import pytest
from cryptography import x509
from cryptography.x509.oid import NameOID
from service_procs import START_TIMEOUT_S, StartService, free_port

from services.hub.hub import HubConfig, hub_zenoh_config
from shared.cli.main import main as pbd
from shared.security.authority import ROLES


def _common_name(path: Path) -> str:
    cert = x509.load_pem_x509_certificate(path.read_bytes())
    return str(cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value)


def test_secure_init_writes_private_files_one_identity_per_role(tmp_path: Path) -> None:
    root = tmp_path / "ids"
    assert pbd(["secure", "init", "--dir", str(root), "--hub-name", "10.77.0.1"]) == 0
    files = [p for p in root.rglob("*") if p.is_file()]
    assert len(files) == 2 + 3 * len(ROLES)
    for path in files:
        assert stat.S_IMODE(path.stat().st_mode) == 0o600, path
    for role in ROLES:
        assert _common_name(root / role / "cert.pem") == role
    hub = x509.load_pem_x509_certificate((root / "hub" / "cert.pem").read_bytes())
    names = hub.extensions.get_extension_for_class(x509.SubjectAlternativeName).value
    assert "10.77.0.1" in {str(ip) for ip in names.get_values_for_type(x509.IPAddress)}


def test_secure_init_refuses_to_overwrite_without_force(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = tmp_path / "ids"
    assert pbd(["secure", "init", "--dir", str(root)]) == 0
    ca = (root / "ca.pem").read_bytes()
    capsys.readouterr()
    assert pbd(["secure", "init", "--dir", str(root)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--force" in err, err
    assert (root / "ca.pem").read_bytes() == ca
    assert pbd(["secure", "init", "--dir", str(root), "--force"]) == 0
    assert (root / "ca.pem").read_bytes() != ca


def _exit_and_log(start: StartService, *args: str) -> tuple[int, str]:
    service = start("services.hub", *args)
    status = service.proc.wait(START_TIMEOUT_S)
    return status, service.log_text()


def test_the_hub_refuses_plain_tcp_beyond_loopback(start_service: StartService) -> None:
    status, log = _exit_and_log(start_service, "--listen", f"tcp/0.0.0.0:{free_port()}")
    assert status == 2
    assert "without TLS" in log and "--insecure" in log and "Traceback" not in log, log


def test_the_hub_with_an_identity_refuses_plain_tcp(
    start_service: StartService, tmp_path: Path
) -> None:
    assert pbd(["secure", "init", "--dir", str(tmp_path / "ids")]) == 0
    status, log = _exit_and_log(
        start_service,
        "--identity",
        str(tmp_path / "ids" / "hub"),
        "--listen",
        f"tcp/127.0.0.1:{free_port()}",
    )
    assert status == 2 and "TLS only" in log and "Traceback" not in log, log


def test_insecure_says_so_loudly(start_service: StartService) -> None:
    # 192.0.2.1 (TEST-NET-1) is no address of this machine: the warning comes before the bind,
    # which then fails, so nothing ever listens beyond loopback here.
    status, log = _exit_and_log(start_service, "--listen", "tcp/192.0.2.1:7447", "--insecure")
    assert status == 1, log
    warnings = [line for line in log.splitlines() if " WARNING " in line]
    assert len(warnings) == 1 and "INSECURE" in warnings[0], log


def test_the_hub_moves_its_rules_to_the_system_prefix(tmp_path: Path) -> None:
    assert pbd(["secure", "init", "--dir", str(tmp_path / "ids")]) == 0
    config = hub_zenoh_config(
        HubConfig(
            identity=tmp_path / "ids" / "hub", prefix="pbd/cell1", listen=("tls/127.0.0.1:1",)
        )
    )
    keys = [
        k for rule in json.loads(config.get_json("access_control/rules")) for k in rule["key_exprs"]
    ]
    keys += [k for f in json.loads(config.get_json("low_pass_filter")) for k in f["key_exprs"]]
    keys += [r["key_expr"] for d in json.loads(config.get_json("downsampling")) for r in d["rules"]]
    assert keys and all(k.startswith("pbd/cell1/") for k in keys), keys
    assert "pbd/cell1/engine/trajectory" in keys


def test_a_service_with_a_missing_identity_says_so_in_one_line(
    start_service: StartService, tmp_path: Path
) -> None:
    service = start_service(
        "services.demostore", "--db", str(tmp_path / "d.sqlite"), "--identity", str(tmp_path)
    )
    assert service.proc.wait(START_TIMEOUT_S) == 2
    log = service.log_text()
    assert "no ca.pem (make one with pbd secure init)" in log and "Traceback" not in log, log
