"""A local certificate authority and one identity (key + certificate) per role.

Keys are EC P-256: generating the CA and six identities takes milliseconds, so tests make their
own per test. Every certificate's common name is its role (``engine``, ``operator``...): the
hub's access control (deploy/zenoh/hub-secure.json5) grants by that name. Each identity's
directory is self-contained (``ca.pem``, ``cert.pem``, ``key.pem``), so deploying one host is
copying one directory; the CA's key stays where ``pbd secure init`` ran.
"""

from __future__ import annotations

import datetime as dt
import ipaddress
import os
from collections.abc import Sequence
from pathlib import Path

from cryptography import x509
from cryptography.hazmat.primitives import hashes, serialization
from cryptography.hazmat.primitives.asymmetric import ec
from cryptography.x509.oid import ExtendedKeyUsageOID, NameOID

#: A private key and its certificate.
Signed = tuple[ec.EllipticCurvePrivateKey, x509.Certificate]

#: The services and the operator client: one identity each.
ROLES = ("hub", "demostore", "engine", "perception", "robot", "operator")

#: Names the hub's certificate answers to unless told more (clients verify the hub's name).
HUB_NAMES_DEFAULT = ("localhost", "127.0.0.1", "::1")

#: How long certificates are valid [days].
VALID_DAYS = 825

CA_KEY = "ca.key"


def write_private(path: Path, data: bytes) -> None:
    # Created 0600 from the start: never readable by others, not even for a moment.
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
    with os.fdopen(fd, "wb") as out:
        out.write(data)
    os.chmod(path, 0o600)  # an existing file (--force) keeps its old mode otherwise


def pem_key(key: ec.EllipticCurvePrivateKey) -> bytes:
    return key.private_bytes(
        serialization.Encoding.PEM,
        serialization.PrivateFormat.PKCS8,
        serialization.NoEncryption(),
    )


def pem_cert(cert: x509.Certificate) -> bytes:
    return cert.public_bytes(serialization.Encoding.PEM)


def _san(names: Sequence[str]) -> x509.SubjectAlternativeName:
    entries: list[x509.GeneralName] = []
    for name in names:
        try:
            entries.append(x509.IPAddress(ipaddress.ip_address(name)))
        except ValueError:
            entries.append(x509.DNSName(name))
    return x509.SubjectAlternativeName(entries)


def _builder(subject: str, issuer: str, key: ec.EllipticCurvePrivateKey) -> x509.CertificateBuilder:
    now = dt.datetime.now(dt.UTC)
    return (
        x509.CertificateBuilder()
        .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, subject)]))
        .issuer_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, issuer)]))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(now - dt.timedelta(minutes=5))  # hosts' clocks differ a little
        .not_valid_after(now + dt.timedelta(days=VALID_DAYS))
    )


def make_authority(name: str = "pbd local CA") -> Signed:
    """A new self-signed CA: its key and certificate."""
    key = ec.generate_private_key(ec.SECP256R1())
    cert = (
        _builder(name, name, key)
        .add_extension(x509.BasicConstraints(ca=True, path_length=0), critical=True)
        .add_extension(
            x509.KeyUsage(
                digital_signature=False,
                content_commitment=False,
                key_encipherment=False,
                data_encipherment=False,
                key_agreement=False,
                key_cert_sign=True,
                crl_sign=True,
                encipher_only=False,
                decipher_only=False,
            ),
            critical=True,
        )
        .sign(key, hashes.SHA256())
    )
    return key, cert


def make_identity(
    role: str,
    ca_key: ec.EllipticCurvePrivateKey,
    ca_cert: x509.Certificate,
    names: Sequence[str] = (),
) -> Signed:
    """A key and a certificate for ``role`` (its common name) signed by the CA.

    ``names`` (DNS names or IP addresses) go into the subject alternative names besides the
    role: a client verifies the hub's certificate against the host it connects to. Every
    certificate may serve both ends of a TLS link (a hub also connects to other routers).
    """
    key = ec.generate_private_key(ec.SECP256R1())
    issuer = ca_cert.subject.get_attributes_for_oid(NameOID.COMMON_NAME)[0].value
    cert = (
        _builder(role, str(issuer), key)
        .add_extension(x509.BasicConstraints(ca=False, path_length=None), critical=True)
        .add_extension(_san([role, *names]), critical=False)
        .add_extension(
            x509.ExtendedKeyUsage(
                [ExtendedKeyUsageOID.SERVER_AUTH, ExtendedKeyUsageOID.CLIENT_AUTH]
            ),
            critical=False,
        )
        .sign(ca_key, hashes.SHA256())
    )
    return key, cert
