"""A PNG of a Rerun recording as its web viewer draws it, taken in headless Chromium
(``trgo replay --screenshot``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def screenshot(rrd: Path, png: Path, wait_s: float = 60.0, size=(1800, 1000)) -> Path:
    """Open ``rrd`` in Rerun's web viewer (served locally by the ``rerun`` CLI) in headless
    Chromium and save a PNG of the page after ``wait_s`` seconds (the wasm viewer and a
    software WebGL need that long). Needs ``chromium`` on PATH and the ``websockets`` package."""
    import asyncio
    import base64
    import os
    import shutil
    import signal
    import subprocess
    import tempfile
    import time
    import urllib.parse
    import urllib.request

    import websockets

    rerun_cli = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        raise FileNotFoundError("chromium not found on PATH (Debian: apt-get install chromium)")
    web_port, grpc_port, debug_port = _free_port(), _free_port(), _free_port()
    # Own process groups: the rerun wrapper and chromium start children that must go too.
    server = subprocess.Popen([rerun_cli, "--serve-web", "--bind", "127.0.0.1", "--web-viewer-port",
                               str(web_port), "--port", str(grpc_port), str(rrd)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, process_group=0)
    profile = tempfile.mkdtemp(prefix="trgo-chromium-")
    browser = subprocess.Popen([chromium, "--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
                                "--use-angle=swiftshader", "--ignore-gpu-blocklist",
                                f"--window-size={size[0]},{size[1]}", f"--remote-debugging-port={debug_port}",
                                f"--user-data-dir={profile}", "about:blank"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, process_group=0)
    proxy = urllib.parse.quote(f"rerun+http://127.0.0.1:{grpc_port}/proxy", safe="")
    url = f"http://127.0.0.1:{web_port}/?url={proxy}"

    async def capture(ws_url: str) -> bytes:
        async with websockets.connect(ws_url, max_size=2**28) as ws:
            counter = 0

            async def call(method, **params):
                nonlocal counter
                counter += 1
                await ws.send(json.dumps({"id": counter, "method": method, "params": params}))
                while True:
                    msg = json.loads(await ws.recv())
                    if msg.get("id") == counter:
                        return msg

            await call("Emulation.setDeviceMetricsOverride", width=size[0], height=size[1],
                       deviceScaleFactor=1, mobile=False)
            await call("Page.navigate", url=url)
            await asyncio.sleep(wait_s)
            return base64.b64decode((await call("Page.captureScreenshot", format="png"))["result"]["data"])

    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                tabs = json.load(urllib.request.urlopen(f"http://127.0.0.1:{debug_port}/json"))
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.3)
        ws_url = next(t["webSocketDebuggerUrl"] for t in tabs if t["type"] == "page")
        png = Path(png)
        png.parent.mkdir(parents=True, exist_ok=True)
        png.write_bytes(asyncio.run(capture(ws_url)))
    finally:
        for p in (browser, server):
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass
            p.wait(timeout=10)
        shutil.rmtree(profile, ignore_errors=True)
    return png
