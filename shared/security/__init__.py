"""Identities and encryption of the system: a local certificate authority, one certificate per
service and operator (common name = the role), and the secure Zenoh profiles that use them
(docs/security.md)."""
