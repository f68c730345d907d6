"""Mermaid diagrams rendered by the real library in headless Chromium, measured.

The page `browser/render.html` loads the npm `mermaid` package pinned in `browser/package.json`
(`npm ci --prefix tests/diagrams/browser`; `.ci/run` does it) and renders each diagram as a
reader's browser does. Chromium is driven over the DevTools protocol on a pipe
(`--remote-debugging-pipe`: NUL-separated JSON on file descriptors 3 and 4), so nothing beyond
the standard library is needed and the test waits for the page's promise, never for a delay.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent / "browser"
PAGE = HERE / "render.html"
MERMAID_JS = HERE / "node_modules" / "mermaid" / "dist" / "mermaid.min.js"
INSTALL = "npm ci --prefix tests/diagrams/browser"


def chromium() -> str | None:
    """Debian's `chromium` on PATH, or None."""
    return shutil.which("chromium")


class Browser:
    """One headless Chromium with one page open on render.html."""

    def __init__(self, timeout: float = 300.0) -> None:
        program = chromium()
        if program is None:
            raise RuntimeError("chromium is not installed")
        self.timeout = timeout
        self._profile = tempfile.TemporaryDirectory(prefix="fsmspec-chromium-")
        self._log = open(Path(self._profile.name) / "chromium.log", "wb")  # noqa: SIM115
        to_child, self._send = os.pipe()
        self._recv, from_child = os.pipe()
        # the child reads commands on fd 3 and writes answers on fd 4: bash moves the pipe ends
        # there (from copies at 10 and above, so neither move overwrites the other end; dash
        # reads only one-digit descriptors) and execs chromium. No preexec_fn: it is unsafe
        # where threads run (pytest-xdist workers).
        ends = [fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in (to_child, from_child)]
        for fd in (to_child, from_child):
            os.close(fd)
        script = f'exec "$0" "$@" 3<&{ends[0]} 4>&{ends[1]} {ends[0]}<&- {ends[1]}>&-'
        self._proc = subprocess.Popen(
            ["bash", "-c", script, program, "--headless", "--no-sandbox", "--disable-gpu",
             "--no-first-run", "--remote-debugging-pipe", "--allow-file-access-from-files",
             f"--user-data-dir={self._profile.name}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=self._log,
            pass_fds=ends)
        for fd in ends:
            os.close(fd)
        self._buffer = b""
        self._next = 0
        self._events: list[dict] = []
        target = self.call("Target.createTarget", url="about:blank")["targetId"]
        self._session = self.call("Target.attachToTarget", targetId=target,
                                  flatten=True)["sessionId"]
        self.call("Page.enable", session=True)
        self.call("Page.navigate", session=True, url=PAGE.as_uri())
        self.wait_event("Page.loadEventFired")

    def call(self, method: str, session: bool = False, **params) -> dict:
        """Send one DevTools command and wait for its answer (events are skipped)."""
        self._next += 1
        message = {"id": self._next, "method": method, "params": params}
        if session:
            message["sessionId"] = self._session
        data = json.dumps(message).encode() + b"\0"
        while data:
            data = data[os.write(self._send, data):]
        while True:
            answer = self._read()
            if "id" not in answer:
                self._events.append(answer)
            elif answer["id"] == self._next:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]

    def wait_event(self, method: str) -> dict:
        """Wait for the page's next event `method` (one that came during a call counts)."""
        while True:
            while self._events:
                event = self._events.pop(0)
                if event.get("method") == method and event.get("sessionId") == self._session:
                    return event.get("params", {})
            self._events.append(self._read())

    def _read(self) -> dict:
        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._recv], [], [], self.timeout)
            if not ready:
                raise TimeoutError(f"chromium did not answer within {self.timeout} s")
            chunk = os.read(self._recv, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe: " + self.log())
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def evaluate(self, expression: str):
        """The value of a JavaScript expression in the page, its promise awaited."""
        result = self.call("Runtime.evaluate", session=True, expression=expression,
                           awaitPromise=True, returnByValue=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"page error: {result['exceptionDetails']}")
        return result["result"].get("value")

    def render(self, items: list[tuple[str, str]]) -> list[dict]:
        """Render (name, mermaid text) pairs; one measurement dict per diagram (render.html)."""
        payload = json.dumps([{"name": n, "text": t} for n, t in items])
        return self.evaluate(f"renderAll({payload})")

    def screenshot(self, clip: dict, path: Path) -> None:
        """A PNG of one region of the page (a rendered diagram's `clip`)."""
        data = self.call("Page.captureScreenshot", session=True, format="png",
                         captureBeyondViewport=True, clip={**clip, "scale": 1})["data"]
        path.write_bytes(base64.b64decode(data))

    def log(self) -> str:
        """The end of what chromium wrote on stderr (for error messages)."""
        self._log.flush()
        text = (Path(self._profile.name) / "chromium.log").read_text("utf-8", "replace")
        return text[-2000:]

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (RuntimeError, TimeoutError, OSError):
            self._proc.kill()
        self._proc.wait(timeout=self.timeout)
        os.close(self._send)
        os.close(self._recv)
        self._log.close()
        self._profile.cleanup()

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
