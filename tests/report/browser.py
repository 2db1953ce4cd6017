"""Headless Chromium driven over the DevTools protocol on a pipe: render a page, check it, screenshot it.

The protocol runs over two file descriptors (Chromium reads commands on fd 3 and writes replies on
fd 4, each message JSON ending in a NUL byte), so nothing but the standard library is needed and no
port is opened. Used by tests/report/test_browser.py and by `make screenshots` for the README's images.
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
import time
from pathlib import Path
from typing import Any

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--remote-debugging-pipe",
)

# Evaluated in the page once it has loaded: what the checks need, as JSON.
PAGE_FACTS = r"""
(() => {
  const vw = document.documentElement.clientWidth;
  const images = [...document.images].map(img => ({alt: img.alt, complete: img.complete, naturalWidth: img.naturalWidth}));
  const toc = [...document.querySelectorAll('nav.toc a[href^="#"]')].map(a => {
    const id = decodeURIComponent(a.getAttribute('href').slice(1));
    const el = document.getElementById(id);
    if (!el) return {id, found: false};
    el.scrollIntoView({block: 'start'});
    const r = el.getBoundingClientRect();
    // lands: the target is rendered (not inside a closed <details>) and scrolled to the top of the
    // viewport, or as near as the end of the page lets it come
    const atEnd = Math.ceil(window.scrollY + window.innerHeight) >= document.documentElement.scrollHeight - 1;
    return {id, found: true, width: r.width, height: r.height, top: r.top, atEnd};
  });
  window.scrollTo(0, 0);
  const clipped = el => { for (let p = el.parentElement; p; p = p.parentElement) {
      const o = getComputedStyle(p).overflowX; if (o === 'auto' || o === 'scroll' || o === 'hidden') return true; } return false; };
  const wide = [...document.body.querySelectorAll('*')].filter(el => {
    const r = el.getBoundingClientRect();
    return r.width > 0 && (r.right > vw + 0.5 || r.left < -0.5 || r.width > vw + 0.5) && !clipped(el);
  }).slice(0, 10).map(el => {
    const name = el.tagName.toLowerCase() + (el.id ? '#' + el.id : '') + (el.className ? '.' + el.className : '');
    return `${name} (${Math.round(el.getBoundingClientRect().width)} px)`;
  });
  return {viewport: vw, scrollWidth: document.documentElement.scrollWidth, images, toc, wide, title: document.title};
})()
"""


def find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return None


class BrowserError(RuntimeError):
    pass


class Browser:
    """One headless Chromium process; `render(path)` opens a local page in a fresh tab and reports on it."""

    def __init__(self, executable: str, timeout: float = 60.0):
        self.timeout = timeout
        self.profile = tempfile.mkdtemp(prefix="pnsa-chromium-")
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def child_fds() -> None:
            # Chromium's protocol pipes are fd 3 (in) and fd 4 (out). The pipes may themselves be 3..6, so
            # copy both above 10 before placing them; the copies are closed after this (close_fds), 3 and 4 kept.
            r_high, w_high = fcntl.fcntl(to_chrome_r, fcntl.F_DUPFD, 10), fcntl.fcntl(from_chrome_w, fcntl.F_DUPFD, 10)
            os.dup2(r_high, 3)
            os.dup2(w_high, 4)

        self.proc = subprocess.Popen(
            [executable, *FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=child_fds,
            pass_fds=(3, 4),
        )
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._buffer = b""
        self._next_id = 0
        self._events: list[dict[str, Any]] = []

    # -- protocol ---------------------------------------------------------------------------------

    def _send(self, method: str, params: dict[str, Any] | None = None, session: str | None = None) -> int:
        self._next_id += 1
        msg: dict[str, Any] = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        return self._next_id

    def _read(self, deadline: float) -> dict[str, Any]:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                raise BrowserError("timed out waiting for Chromium")
            ready, _, _ = select.select([self._from_chrome], [], [], left)
            if ready:
                chunk = os.read(self._from_chrome, 1 << 20)
                if not chunk:
                    raise BrowserError("Chromium closed the protocol pipe")
                self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(raw)

    def call(self, method: str, params: dict[str, Any] | None = None, session: str | None = None) -> dict[str, Any]:
        ident = self._send(method, params, session)
        deadline = time.monotonic() + self.timeout
        while True:
            msg = self._read(deadline)
            if msg.get("id") == ident:
                if "error" in msg:
                    raise BrowserError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            self._events.append(msg)

    def wait_for(self, method: str, session: str) -> dict[str, Any]:
        deadline = time.monotonic() + self.timeout
        for i, msg in enumerate(self._events):
            if msg.get("method") == method and msg.get("sessionId") == session:
                return self._events.pop(i)
        while True:
            msg = self._read(deadline)
            if msg.get("method") == method and msg.get("sessionId") == session:
                return msg
            self._events.append(msg)

    # -- pages ------------------------------------------------------------------------------------

    def render(self, path: Path, width: int = 1280, height: int = 900, screenshot: Path | None = None,
               clip_height: int | None = None, clip_top: int = 0, clip_at: str | None = None,
               measure: str | None = None) -> dict[str, Any]:
        """Open a local file at the given viewport; return its facts, console errors and the URLs it requested.

        measure    -- a JavaScript expression evaluated in the loaded page; its JSON value is the result's `measured`

        screenshot -- write a PNG of the page there: the viewport, or `clip_height` px from `clip_top` (or from
                      the element with id `clip_at`, when given)
        """
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        try:
            for domain in ("Page", "Runtime", "Log", "Network"):
                self.call(f"{domain}.enable", session=session)
            self.call("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                      session=session)
            self._events.clear()
            self.call("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=session)
            self.wait_for("Page.loadEventFired", session)
            facts = self.call("Runtime.evaluate", {"expression": PAGE_FACTS, "returnByValue": True}, session=session)
            if "exceptionDetails" in facts:
                raise BrowserError(f"the check script failed: {facts['exceptionDetails']}")
            result = facts["result"]["value"]
            if measure is not None:
                got = self.call("Runtime.evaluate", {"expression": measure, "returnByValue": True}, session=session)
                if "exceptionDetails" in got:
                    raise BrowserError(f"the measuring script failed: {got['exceptionDetails']}")
                result["measured"] = got["result"]["value"]
            if screenshot is not None:
                if clip_at is not None:
                    where = f"document.getElementById({json.dumps(clip_at)}).getBoundingClientRect().top + window.scrollY"
                    clip_top = int(self.call("Runtime.evaluate", {"expression": where, "returnByValue": True}, session=session)["result"]["value"])
                    clip_height = clip_height or height
                params: dict[str, Any] = {"format": "png"}
                if clip_height:
                    params["clip"] = {"x": 0, "y": clip_top, "width": width, "height": clip_height, "scale": 1}
                    params["captureBeyondViewport"] = True
                shot = self.call("Page.captureScreenshot", params, session=session)
                Path(screenshot).write_bytes(base64.b64decode(shot["data"]))
            mine = [e for e in self._events if e.get("sessionId") == session]
            result["console_errors"] = [_error_text(e) for e in mine if _is_error(e)]
            result["requests"] = [e["params"]["request"]["url"] for e in mine if e.get("method") == "Network.requestWillBeSent"]
            return result
        finally:
            self.call("Target.closeTarget", {"targetId": target})

    def close(self) -> None:
        try:
            self._send("Browser.close")
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        finally:
            os.close(self._to_chrome)
            os.close(self._from_chrome)
            shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _is_error(event: dict[str, Any]) -> bool:
    method, params = event.get("method"), event.get("params", {})
    if method == "Runtime.consoleAPICalled":
        return params.get("type") in ("error", "assert")
    if method == "Runtime.exceptionThrown":
        return True
    if method == "Log.entryAdded":
        return params.get("entry", {}).get("level") == "error"
    return False


def _error_text(event: dict[str, Any]) -> str:
    params = event.get("params", {})
    if event.get("method") == "Log.entryAdded":
        entry = params.get("entry", {})
        return f"{entry.get('source')}: {entry.get('text')} {entry.get('url', '')}".strip()
    if event.get("method") == "Runtime.exceptionThrown":
        return str(params.get("exceptionDetails", {}).get("text"))
    return " ".join(str(a.get("value", a.get("description", ""))) for a in params.get("args", []))
