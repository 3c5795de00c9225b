"""Headless Chromium driven over its DevTools protocol: open a page, read its text, take
pictures. For the web viewer check of ``make render``; Chromium draws WebGL with SwiftShader
(software), so no GPU or display is needed.
"""

from __future__ import annotations

import base64
import http.client
import itertools
import json
import os
import signal
import subprocess
import tempfile
import time
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from service_procs import free_port, wait_until
from websockets.sync.client import ClientConnection, connect

#: Chromium's own start, until its DevTools endpoint answers [s].
START_TIMEOUT_S = 30.0
#: One DevTools call [s] (a screenshot of a busy software-rendered page takes seconds).
CALL_TIMEOUT_S = 60.0

FLAGS = (
    "--headless=new",
    "--no-sandbox",  # as root in a container
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--no-first-run",
)


class Page:
    """One tab of a running Chromium."""

    def __init__(self, ws: ClientConnection) -> None:
        self._ws = ws
        self._ids = itertools.count(1)

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send a DevTools command and return its result (events meanwhile are dropped)."""
        ident = next(self._ids)
        self._ws.send(json.dumps({"id": ident, "method": method, "params": params}))
        deadline = time.monotonic() + CALL_TIMEOUT_S
        while (left := deadline - time.monotonic()) > 0:
            message = json.loads(self._ws.recv(timeout=left))
            if message.get("id") == ident:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                result: dict[str, Any] = message.get("result", {})
                return result
        raise TimeoutError(f"{method}: no answer within {CALL_TIMEOUT_S} s")

    def evaluate(self, expression: str) -> Any:
        """The value of a JavaScript expression in the page."""
        return self.call("Runtime.evaluate", expression=expression).get("result", {}).get("value")

    def text(self) -> str:
        """The page's visible DOM text (a canvas app such as Rerun's viewer has none)."""
        return str(self.evaluate("document.body ? document.body.innerText : ''") or "")

    def screenshot(self, path: Path) -> Path:
        """A PNG of the whole window."""
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path.write_bytes(base64.b64decode(data))
        return path


@contextmanager
def headless_page(chromium: str, url: str, width: int = 1600, height: int = 1000) -> Iterator[Page]:
    """Start Chromium on a free DevTools port, open ``url`` in its tab, stop it after."""
    port = free_port()
    # Its helpers may still write to the profile as it goes: a leftover is not the test's fault.
    with tempfile.TemporaryDirectory(prefix="pbd-chromium-", ignore_cleanup_errors=True) as profile:
        argv = [
            chromium,
            *FLAGS,
            f"--remote-debugging-port={port}",
            f"--user-data-dir={profile}",
            f"--window-size={width},{height}",
            "about:blank",
        ]
        proc = subprocess.Popen(  # its own process group: its helpers are stopped with it
            argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
        )
        try:
            tabs: list[dict[str, Any]] = []

            def listening() -> bool:
                if proc.poll() is not None:
                    raise RuntimeError(f"chromium exited at start (status {proc.returncode})")
                try:
                    with urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2) as r:
                        tabs[:] = json.load(r)
                except (OSError, ValueError, http.client.HTTPException):
                    return False
                return any(t.get("type") == "page" for t in tabs)

            wait_until(listening, START_TIMEOUT_S, "Chromium's DevTools endpoint", poll_s=0.1)
            target = next(t for t in tabs if t.get("type") == "page")
            # No keepalive pings: a page busy compiling WebAssembly answers them late.
            with connect(target["webSocketDebuggerUrl"], max_size=2**27, ping_interval=None) as ws:
                page = Page(ws)
                page.call("Page.enable")
                page.call("Page.navigate", url=url)
                yield page
        finally:
            _stop_group(proc)


def _stop_group(proc: subprocess.Popen[bytes]) -> None:
    """SIGTERM Chromium's process group, SIGKILL it if it lingers."""
    for sig, wait_s in ((signal.SIGTERM, 10.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(wait_s)
            return
        except subprocess.TimeoutExpired:
            continue
