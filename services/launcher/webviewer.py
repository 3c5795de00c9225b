"""``make up VIEWER=web``: Rerun's web viewer for the live run, for a lab PC without a display.

The ``rerun`` binary of the rerun-sdk wheel serves it (``rerun --serve-web``): a gRPC server the
services stream to, as to any live viewer (``--viewer 127.0.0.1:GRPC``), and the web viewer
over HTTP, which a browser on any machine that reaches it opens (``http://HOST:9090/?url=…``).
Both bind to loopback unless told otherwise (``--web-bind 0.0.0.0`` on a trusted lab network:
the viewer has no authentication). The launcher starts it before the services, in its own
process group, and stops it after them.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from shared.errors import PbdError

#: The launcher's ``--viewer`` value that asks for the web viewer (``make up VIEWER=web``).
WEB = "web"
#: The web viewer's HTTP port and its gRPC server's port (rerun's defaults).
WEB_PORT = 9090
GRPC_PORT = 9876
START_TIMEOUT_S = 30.0  # [s] until both ports accept connections


class WebViewerError(PbdError):
    """The web viewer could not be started; the text is the one line shown."""


@dataclass
class WebViewer:
    """A running ``rerun --serve-web``: its process and addresses."""

    proc: subprocess.Popen[bytes]
    bind: str
    web_port: int
    grpc_port: int

    @property
    def viewer(self) -> str:
        """What the services stream to (the launcher's ``--viewer``)."""
        return f"127.0.0.1:{self.grpc_port}"

    def page(self, host: str | None = None) -> str:
        """The URL a browser opens: the viewer, connected to the live run."""
        where = host or ("127.0.0.1" if self.bind in ("127.0.0.1", "0.0.0.0") else self.bind)
        source = quote(f"rerun+http://{where}:{self.grpc_port}/proxy", safe="")
        return f"http://{where}:{self.web_port}/?url={source}"

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGTERM, then SIGKILL after ``timeout_s`` [s]."""
        if self.proc.poll() is not None:
            return
        os.killpg(self.proc.pid, signal.SIGTERM)
        try:
            self.proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait(timeout_s)


def _open(host: str, port: int) -> bool:
    try:
        socket.create_connection((host, port), timeout=0.2).close()
    except OSError:
        return False
    return True


def start_web_viewer(
    rerun: Path,
    bind: str = "127.0.0.1",
    web_port: int = WEB_PORT,
    grpc_port: int = GRPC_PORT,
    log: Path | None = None,
) -> WebViewer:
    """Start ``rerun --serve-web`` and wait until it serves; :class:`WebViewerError` if a port
    is taken or it does not come up."""
    probe = "127.0.0.1" if bind == "0.0.0.0" else bind
    for port in (web_port, grpc_port):
        if _open(probe, port):
            raise WebViewerError(f"port {port} is in use: is a viewer running already?")
    argv = [str(rerun), "--serve-web", "--bind", bind, "--port", str(grpc_port),
            "--web-viewer-port", str(web_port)]  # fmt: skip
    sink = open(log, "ab") if log is not None else subprocess.DEVNULL  # noqa: SIM115
    proc = subprocess.Popen(argv, stdout=sink, stderr=subprocess.STDOUT, start_new_session=True)
    viewer = WebViewer(proc, bind, web_port, grpc_port)
    deadline = time.monotonic() + START_TIMEOUT_S
    while not (_open(probe, web_port) and _open(probe, grpc_port)):
        if proc.poll() is not None or time.monotonic() > deadline:
            viewer.stop()
            raise WebViewerError(
                f"rerun --serve-web did not come up on ports {web_port}, {grpc_port}"
            )
        time.sleep(0.1)
    return viewer
