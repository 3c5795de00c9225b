# Sourced by the host scripts of this directory: the hub's endpoint and each role's identity.
#
#   HUB          the workstation's address on the cell network (required), e.g. 10.77.0.1
#   PORT         the hub's port (default 7447)
#   IDENTITIES   a directory of `pbd secure init --hub-name $HUB` (a host needs only the
#                directories of its own roles): TLS with one certificate per service and the
#                hub's access control (docs/security.md). Unset: plain TCP, and the hub runs
#                --insecure, loudly: anyone on that network can then move the arm.
#   PYTHON       the interpreter with the project installed (default .venv/bin/python)
: "${HUB:?set HUB to the address of the workstation on the cell network, e.g. HUB=10.77.0.1}"
PORT=${PORT:-7447}
PYTHON=${PYTHON:-.venv/bin/python}
if [[ -n ${IDENTITIES:-} ]]; then
    ENDPOINT="tls/$HUB:$PORT"
else
    ENDPOINT="tcp/$HUB:$PORT"
fi

# The options naming role $1's identity, in the array ID (empty without IDENTITIES).
identity() {
    if [[ -n ${IDENTITIES:-} ]]; then ID=(--identity "$IDENTITIES/$1"); else ID=(); fi
}
