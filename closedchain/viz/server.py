"""A meshcat server bound to 127.0.0.1 on a chosen web port.

meshcat's own ``meshcat-server`` picks its port itself; this runs the same
``ZMQWebSocketBridge`` with ``host="127.0.0.1"`` and the port we choose.

    python -m closedchain.viz.server --port 7000
"""

from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
from dataclasses import dataclass


def port_free(port: int) -> bool:
    """Whether 127.0.0.1:port can be bound."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def free_port(start: int, attempts: int = 200) -> int:
    """The first free port from ``start`` on."""
    for p in range(start, start + attempts):
        if p < 65536 and port_free(p):
            return p
    raise OSError(f"no free port in {start}..{start + attempts - 1}")


@dataclass
class Server:
    """A running server process and its addresses."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


def start(port: int) -> Server:
    """Start the server on 127.0.0.1:port (the port must be free)."""
    zmq_port = free_port(6000 + (port % 1000))
    args = [sys.executable, "-u", "-m", "closedchain.viz.server", "--port", str(port),
            "--zmq-port", str(zmq_port)]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, env=dict(os.environ))
    urls: dict[str, str] = {}
    while len(urls) < 2:
        line = proc.stdout.readline().decode().strip()
        if not line and proc.poll() is not None:
            err = proc.stderr.read().decode()
            raise OSError(f"the meshcat server did not start: {err.strip()[-400:]}")
        if "=" in line:
            k, v = line.split("=", 1)
            urls[k] = v
    return Server(proc, urls["zmq_url"], urls["web_url"])


def main() -> int:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--zmq-port", type=int, required=True)
    a = ap.parse_args()
    bridge = ZMQWebSocketBridge(zmq_url=f"tcp://127.0.0.1:{a.zmq_port}", host="127.0.0.1",
                                port=a.port)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: bridge.ioloop.add_callback_from_signal(
        bridge.ioloop.stop))
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
