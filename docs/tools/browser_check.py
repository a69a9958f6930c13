"""Open pages of the built documentation in headless Chromium and check that each one
renders: its title is set, every image has loaded, no console error, uncaught exception
or failed request occurred; optionally save a screenshot of each.

The pages are served over HTTP on the loopback interface (as a reader's browser would load
them, so that relative requests behave as on a web server), and Chromium is driven through
its DevTools protocol (tornado's websocket client, installed with dask.distributed).

Run: ``python docs/tools/browser_check.py docs/_build/html index.html reference/api.html
[--screenshots DIR]``; prints a line per page and "N passed, M failed", and exits with 1
when a page fails. Chromium is
``/usr/bin/chromium`` unless ``--chromium`` names another.
"""

from __future__ import annotations

import argparse
import asyncio
import base64
import functools
import http.server
import json
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

#: JavaScript run in each page once it has loaded: its title and the state of its images.
PAGE_STATE = """JSON.stringify({
  title: document.title,
  text: document.body ? document.body.innerText.length : 0,
  images: Array.from(document.images).map(i => ({src: i.currentSrc || i.src,
                                                 ok: i.complete && i.naturalWidth > 0}))
})"""
#: Screenshots show the whole page down to this height (CSS pixels).
MAX_SHOT_HEIGHT = 4000
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--window-size=1280,900",
    "--remote-debugging-port=0",
)


def serve(root: Path) -> tuple[http.server.ThreadingHTTPServer, int]:
    """An HTTP server of ``root`` on 127.0.0.1 in a thread of its own, and its port."""
    handler = functools.partial(_QuietHandler, directory=str(root))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, server.server_address[1]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


def start_chromium(binary: str, profile: Path) -> tuple[subprocess.Popen, str]:
    """Chromium with a DevTools port, and the websocket address of its first page."""
    proc = subprocess.Popen(
        [binary, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "about:blank"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    port_file = profile / "DevToolsActivePort"
    deadline = time.monotonic() + 30
    while not port_file.exists() or not port_file.read_text().strip():
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError("chromium did not open its DevTools port")
        time.sleep(0.1)
    port = int(port_file.read_text().split()[0])
    for _ in range(100):
        try:
            with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=5) as r:
                pages = [t for t in json.load(r) if t.get("type") == "page"]
            if pages:
                return proc, pages[0]["webSocketDebuggerUrl"]
        except OSError:
            pass
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("chromium has no page target")


class DevTools:
    """A minimal DevTools-protocol connection: commands with ids, events collected."""

    def __init__(self, socket):
        self.socket, self.next_id, self.events = socket, 0, []

    async def call(self, method: str, **params) -> dict:
        self.next_id += 1
        ident = self.next_id
        await self.socket.write_message(
            json.dumps({"id": ident, "method": method, "params": params})
        )
        while True:
            message = json.loads(await self.socket.read_message())
            if message.get("id") == ident:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)

    async def wait_for(self, method: str, timeout: float) -> bool:
        """Read events until ``method`` arrives (True) or ``timeout`` passes (False)."""
        deadline = time.monotonic() + timeout
        if any(e.get("method") == method for e in self.events):
            return True
        while time.monotonic() < deadline:
            try:
                raw = await asyncio.wait_for(
                    self.socket.read_message(), deadline - time.monotonic()
                )
            except asyncio.TimeoutError:
                return False
            message = json.loads(raw)
            self.events.append(message)
            if message.get("method") == method:
                return True
        return False

    async def drain(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            try:
                raw = await asyncio.wait_for(
                    self.socket.read_message(), deadline - time.monotonic()
                )
            except asyncio.TimeoutError:
                return
            self.events.append(json.loads(raw))


def problems_in(events: list[dict]) -> list[str]:
    """Console errors, uncaught exceptions and failed requests among the events."""
    out = []
    for event in events:
        method, params = event.get("method"), event.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            args = " ".join(
                str(a.get("value", a.get("description", ""))) for a in params.get("args", [])
            )
            out.append(f"console.{params['type']}: {args}")
        elif method == "Runtime.exceptionThrown":
            details = params.get("exceptionDetails", {})
            text = details.get("exception", {}).get("description") or details.get("text")
            out.append(f"exception: {text}")
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            entry = params["entry"]
            out.append(f"log error: {entry.get('text')} {entry.get('url', '')}".strip())
        elif method == "Network.loadingFailed" and not params.get("canceled"):
            out.append(f"request failed: {params.get('errorText')}")
    return out


async def check_page(tools: DevTools, url: str, screenshot: Path | None) -> list[str]:
    """Load ``url`` and return what is wrong with it (empty when it renders cleanly)."""
    tools.events = []
    await tools.call("Page.navigate", url=url)
    if not await tools.wait_for("Page.loadEventFired", 60):
        return [f"{url}: no load event within 60 s"]
    await tools.drain(1.0)
    state = json.loads(
        (await tools.call("Runtime.evaluate", expression=PAGE_STATE, returnByValue=True))["result"][
            "value"
        ]
    )
    found = [f"{url}: {p}" for p in problems_in(tools.events)]
    if not state["title"] or state["text"] < 100:
        found.append(f"{url}: the page is empty (title {state['title']!r})")
    found += [f"{url}: image not loaded: {img['src']}" for img in state["images"] if not img["ok"]]
    if screenshot is not None:
        size = (await tools.call("Page.getLayoutMetrics"))["cssContentSize"]
        clip = {
            "x": 0,
            "y": 0,
            "width": size["width"],
            "height": min(size["height"], MAX_SHOT_HEIGHT),
            "scale": 1,
        }
        shot = await tools.call(
            "Page.captureScreenshot", format="png", clip=clip, captureBeyondViewport=True
        )
        screenshot.write_bytes(base64.b64decode(shot["data"]))
    return found


async def check_pages(ws_url: str, base: str, pages, shots: Path | None) -> list[str]:
    from tornado.websocket import websocket_connect

    socket = await websocket_connect(ws_url, max_message_size=64 * 2**20)
    tools = DevTools(socket)
    for domain in ("Page", "Runtime", "Log", "Network"):
        await tools.call(f"{domain}.enable")
    found, failed = [], 0
    for page in pages:
        shot = shots / (page.replace("/", "_").removesuffix(".html") + ".png") if shots else None
        problems = await check_page(tools, f"{base}/{page}", shot)
        print(f"{'FAIL' if problems else 'ok  '} {page}" + (f" -> {shot}" if shot else ""))
        found += problems
        failed += bool(problems)
    socket.close()
    print(f"{len(pages) - failed} passed, {failed} failed")
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("root", type=Path, help="the built site (docs/_build/html)")
    parser.add_argument("pages", nargs="+", help="pages relative to the root")
    parser.add_argument("--screenshots", type=Path, help="save a PNG of each page here")
    parser.add_argument("--chromium", default=shutil.which("chromium") or "/usr/bin/chromium")
    args = parser.parse_args(argv)
    missing = [p for p in args.pages if not (args.root / p).is_file()]
    if missing:
        print(f"not built: {missing}", file=sys.stderr)
        return 1
    if args.screenshots:
        args.screenshots.mkdir(parents=True, exist_ok=True)
    server, port = serve(args.root)
    with tempfile.TemporaryDirectory() as profile:
        proc, ws_url = start_chromium(args.chromium, Path(profile))
        try:
            found = asyncio.run(
                check_pages(ws_url, f"http://127.0.0.1:{port}", args.pages, args.screenshots)
            )
        finally:
            proc.terminate()
            proc.wait(timeout=30)
            server.shutdown()
    for problem in found:
        print(problem, file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    raise SystemExit(main())
