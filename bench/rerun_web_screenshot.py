"""End-to-end check of ``play.py --rerun serve``: open the served web viewer in headless Chromium, save screenshots.

    python bench/rerun_web_screenshot.py                       # zero agent, 150 steps, shots after 30/60/90 s
    python bench/rerun_web_screenshot.py --out shots --wait 40 80 --play-args --agent zero --script demo

Needs Debian's ``chromium`` (``apt-get install chromium fonts-dejavu-core``). Rendering is software WebGL
(SwiftShader), so the viewer streams a recording slowly: wait a minute or more. Not part of the test suite (slow).
Chromium is driven over the DevTools protocol with a minimal WebSocket client written here (stdlib only).
The flags are those of ``docs/notes/sources.md`` §S15.
"""

from __future__ import annotations

import argparse
import base64
import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM_FLAGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars",
]


class WebSocket:
    """Just enough of RFC 6455 for the DevTools protocol: text frames out (masked), frames in."""

    def __init__(self, url: str, timeout: float = 60.0):
        assert url.startswith("ws://"), url
        hostport, _, path = url[5:].partition("/")
        host, _, port = hostport.partition(":")
        self.sock = socket.create_connection((host, int(port or 80)), timeout=timeout)
        key = base64.b64encode(os.urandom(16)).decode()
        req = (f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
               f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n")
        self.sock.sendall(req.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("websocket handshake: connection closed")
            head += chunk
        status, _, self.buf = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise ConnectionError(f"websocket handshake failed: {status[:200]!r}")

    def send(self, text: str) -> None:
        data = text.encode()
        n = len(data)
        header = bytes([0x81])
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", n)
        mask = os.urandom(4)
        self.sock.sendall(header + mask + bytes(b ^ mask[i % 4] for i, b in enumerate(data)))

    def _read(self, n: int) -> bytes:
        while len(self.buf) < n:
            chunk = self.sock.recv(1 << 20)
            if not chunk:
                raise ConnectionError("websocket closed")
            self.buf += chunk
        out, self.buf = self.buf[:n], self.buf[n:]
        return out

    def recv(self) -> str:
        parts = []
        while True:
            b0, b1 = self._read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", self._read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", self._read(8))[0]
            mask = self._read(4) if b1 & 0x80 else None
            payload = self._read(n)
            if mask:
                payload = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
            opcode = b0 & 0x0F
            if opcode == 0x9:  # ping: ignore (Chromium does not require pongs here)
                continue
            if opcode == 0x8:
                raise ConnectionError("websocket closed by peer")
            parts.append(payload)
            if b0 & 0x80:
                return b"".join(parts).decode()

    def close(self) -> None:
        self.sock.close()


class DevTools:
    """Commands to one page target."""

    def __init__(self, ws_url: str):
        self.ws = WebSocket(ws_url)
        self.next_id = 0
        self.console: list[str] = []

    def call(self, method: str, **params: Any) -> dict:
        self.next_id += 1
        my = self.next_id
        self.ws.send(json.dumps({"id": my, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg.get("result", {})
            if msg.get("method") == "Runtime.consoleAPICalled":
                args = msg["params"].get("args", [])
                self.console.append(" ".join(str(a.get("value", a.get("description", ""))) for a in args))

    def screenshot(self, path: Path) -> int:
        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        path.write_bytes(data)
        return len(data)


def wait_for_line(proc: subprocess.Popen, marker: str, timeout: float) -> str:
    """Read the child's stdout until a line containing ``marker``; return that line."""
    end = time.time() + timeout
    assert proc.stdout is not None
    while time.time() < end:
        line = proc.stdout.readline()
        if not line:
            if proc.poll() is not None:
                raise RuntimeError(f"play.py exited with {proc.returncode} before printing {marker!r}")
            continue
        print(f"  play.py| {line.rstrip()}", flush=True)
        if marker in line:
            return line
    raise TimeoutError(f"play.py did not print {marker!r} within {timeout} s")


def image_stats(path: Path) -> str:
    try:
        from PIL import Image, ImageStat
    except ImportError:
        return ""
    im = Image.open(path).convert("RGB")
    st = ImageStat.Stat(im)
    colors = len(im.getcolors(1 << 20) or [])
    return f"{im.size[0]}x{im.size[1]}, mean {[round(m) for m in st.mean]}, std {[round(s) for s in st.stddev]}, " \
           f"{colors} colours"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--out", default="bench/rerun_web", help="folder for the screenshots (default bench/rerun_web)")
    p.add_argument("--wait", type=float, nargs="+", default=[30.0, 60.0, 90.0],
                   help="seconds after opening the page at which to take screenshots")
    p.add_argument("--web-port", type=int, default=9090)
    p.add_argument("--grpc-port", type=int, default=9876)
    p.add_argument("--debug-port", type=int, default=9222, help="Chromium remote debugging port")
    p.add_argument("--size", default="1600,1000", help="browser window size W,H")
    p.add_argument("--chromium", default=None, help="browser binary (default: chromium on PATH)")
    p.add_argument("--play-args", nargs=argparse.REMAINDER, default=["--agent", "zero", "--steps", "150"],
                   help="arguments for play.py (after --rerun serve ...); default: --agent zero --steps 150")
    args = p.parse_args(argv)
    browser = args.chromium or shutil.which("chromium") or shutil.which("chromium-browser")
    if not browser:
        print("error: no chromium on PATH (apt-get install chromium fonts-dejavu-core)", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    serve_s = max(args.wait) + 120
    cmd = [sys.executable, str(ROOT / "play.py"), *args.play_args, "--rerun", "serve", "--web-port",
           str(args.web_port), "--grpc-port", str(args.grpc_port), "--serve-seconds", str(serve_s)]
    print("running:", " ".join(cmd), flush=True)
    player = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
    chrome = None
    profile = tempfile.mkdtemp(prefix="omninet-chromium-")
    try:
        url = wait_for_line(player, "rerun web viewer:", 120).split("viewer:", 1)[1].strip()
        wait_for_line(player, "serving the recording", 600)  # the whole run is in the server's buffer
        chrome = subprocess.Popen(
            [browser, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={args.size}",
             f"--remote-debugging-port={args.debug_port}", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        targets: list[dict] = []
        for _ in range(100):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{args.debug_port}/json/list", timeout=2) as r:
                    targets = [t for t in json.load(r) if t.get("type") == "page"]
                if targets:
                    break
            except OSError:
                pass
            time.sleep(0.2)
        if not targets:
            raise RuntimeError("chromium did not open a debuggable page")
        dt = DevTools(targets[0]["webSocketDebuggerUrl"])
        dt.call("Page.enable")
        dt.call("Runtime.enable")
        w, h = (int(v) for v in args.size.split(","))
        dt.call("Emulation.setDeviceMetricsOverride", width=w, height=h, deviceScaleFactor=1, mobile=False)
        print(f"opening {url}", flush=True)
        dt.call("Page.navigate", url=url)
        t0 = time.time()
        shots = []
        for k, wait in enumerate(sorted(args.wait)):
            time.sleep(max(0.0, t0 + wait - time.time()))
            path = out / f"rerun_web_{k}_{int(wait)}s.png"
            size = dt.screenshot(path)
            shots.append(path)
            print(f"screenshot {path} after {wait:.0f} s: {size} bytes; {image_stats(path)}", flush=True)
        title = dt.call("Runtime.evaluate", expression="document.title", returnByValue=True)
        print(f"page title: {title.get('result', {}).get('value')!r}")
        notable = [c.splitlines()[0][:200] for c in dt.console if c.strip() and not c.lstrip().startswith("DEBUG")]
        if notable:
            print("browser console (non-debug, last 10):\n  " + "\n  ".join(notable[-10:]))
        dt.ws.close()
        print(f"done: {len(shots)} screenshots in {out}/ (the last one is the one to look at)")
        return 0
    finally:
        for proc in (chrome, player):
            if proc is not None and proc.poll() is None:
                proc.terminate()
                try:
                    proc.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    proc.kill()
        shutil.rmtree(profile, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
