"""A meshcat server on a chosen web port, bound to one address (127.0.0.1 by default).

meshcat 0.3.2's ``ZMQWebSocketBridge`` uses its ``host`` for the ZeroMQ socket and the
printed URL, but calls tornado's ``app.listen(port)`` without an address, which listens on
every interface. :class:`BoundBridge` gives tornado the address; ZeroMQ (the channel from
closedchain to the server) is always on 127.0.0.1.

    python -m closedchain.viz.server --port 7000 --zmq-port 6000 [--host 127.0.0.1]

The server stops on SIGTERM, and by itself when the process that started it is gone.
"""

from __future__ import annotations

import argparse
import errno
import ipaddress
import os
import signal
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass

#: The address served unless ``--host`` says otherwise.
DEFAULT_HOST = "127.0.0.1"


def _sockaddr(host: str, port: int) -> tuple[int, tuple]:
    """(address family, socket address) of a numeric host (no name lookup)."""
    family, _, _, _, addr = socket.getaddrinfo(
        host, port, type=socket.SOCK_STREAM, flags=socket.AI_NUMERICHOST | socket.AI_PASSIVE)[0]
    return family, addr


def _bind(family: int, addr: tuple) -> None:
    """Bind (and release) a TCP socket as tornado would (SO_REUSEADDR, IPv6 only on v6)."""
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        if family == socket.AF_INET6:
            s.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
        s.bind(addr)


def check_host(host: str) -> None:
    """Check that ``host`` is an IP address of this machine (one that can be bound).

    Raises:
        ValueError: Not an IP address (host names are not looked up).
        OSError: Not an address of this machine (or not bindable).
    """
    ipaddress.ip_address(host.split("%", 1)[0])  # ValueError; a scoped v6 address keeps %if
    _bind(*_sockaddr(host, 0))


def is_loopback(host: str) -> bool:
    """Whether ``host`` (an IP address) is a loopback address (127.0.0.0/8, ::1)."""
    return ipaddress.ip_address(host.split("%", 1)[0]).is_loopback


def is_wildcard(host: str) -> bool:
    """Whether ``host`` is 0.0.0.0 or :: (every interface of its family)."""
    return ipaddress.ip_address(host.split("%", 1)[0]).is_unspecified


def exposure_warning(host: str, port: int) -> str | None:
    """The one-line warning for serving a non-loopback address (``None`` on loopback)."""
    if is_loopback(host):
        return None
    where = (f"every {'IPv6' if ':' in host else 'IPv4'} interface ({host})" if is_wildcard(host)
             else host)
    return (f"closedchain: warning: the viewer listens on {where}, port {port}, not on "
            "loopback: the scene is visible to anyone who can reach that address")


def web_url(host: str, port: int) -> str:
    """The viewer's URL; a wildcard host is shown as the loopback address of its family."""
    if is_wildcard(host):
        host = "::1" if ":" in host else "127.0.0.1"
    shown = f"[{host}]" if ":" in host else host
    return f"http://{shown}:{port}/static/"


def port_free(port: int, host: str = DEFAULT_HOST) -> bool:
    """Whether ``port`` is free: bindable on ``host`` and held by no socket on any interface.

    Besides ``host:port`` itself, the wildcard addresses 0.0.0.0 and :: are tried (bound,
    never listened on), so a port held on another interface -- another loopback address, the
    LAN address, IPv6 -- counts as taken.

    Raises:
        OSError: ``host:port`` cannot be bound for another reason than being in use (not an
            address of this machine, a privileged port).
    """
    try:
        _bind(*_sockaddr(host, port))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            return False
        raise
    for wildcard in ("0.0.0.0", "::"):
        try:
            _bind(*_sockaddr(wildcard, port))
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                return False
            # no IPv6 on this machine, and the like: nothing can hold the port there
    return True


def free_port(start: int, attempts: int = 200, host: str = DEFAULT_HOST) -> int:
    """The first free port (see :func:`port_free`) from ``start`` on."""
    for p in range(start, start + attempts):
        if p < 65536 and port_free(p, host):
            return p
    raise OSError(f"no free port in {start}..{start + attempts - 1}")


@dataclass
class Server:
    """A running server process and its addresses."""

    process: subprocess.Popen
    zmq_url: str
    web_url: str

    def stop(self) -> None:
        """Stop the server process (SIGTERM, then SIGKILL after 5 s)."""
        if self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()


#: Starts tried when a port found free is taken before the server binds it: another
#: process chose it at the same moment (two viewers started together, parallel tests).
START_ATTEMPTS = 5


class _PortTaken(OSError):
    """The server could not bind a port it was given (taken since it was found free)."""


def start(port: int, host: str = DEFAULT_HOST, *, any_port: bool = False) -> Server:
    """Start the server on ``host:port`` (free, see :func:`port_free`); ZeroMQ on 127.0.0.1,
    at a free port chosen here.

    A port can be taken between the check that it is free and the server binding it; the
    server is then started again on the next free ZeroMQ port (and, with ``any_port`` -- a
    web port chosen by the caller for itself, not the user's ``--port`` -- the next free web
    port), up to :data:`START_ATTEMPTS` times.

    Raises:
        OSError: The server did not start (with the end of its error output).
    """
    zmq_from = 6000 + (port % 1000)
    for attempt in range(START_ATTEMPTS):
        zmq_port = free_port(zmq_from)
        try:
            return _start(port, zmq_port, host)
        except _PortTaken as exc:
            if attempt == START_ATTEMPTS - 1:
                raise OSError(str(exc)) from None
            zmq_from = zmq_port + 1
            if any_port:
                port = free_port(port + 1, host=host)
    raise AssertionError("unreachable")


def _start(port: int, zmq_port: int, host: str) -> Server:
    """One start of the server process on those ports."""
    args = [sys.executable, "-u", "-m", "closedchain.viz.server", "--port", str(port),
            "--zmq-port", str(zmq_port), "--host", host, "--parent", str(os.getpid())]
    # stderr goes to a file, not a pipe nobody reads while the server runs (meshcat logs a
    # line per websocket connection: a full pipe would stall the server)
    errors = tempfile.TemporaryFile()
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=errors,
                            start_new_session=True, env=dict(os.environ))
    assert proc.stdout is not None
    urls: dict[str, str] = {}
    while len(urls) < 2:
        line = proc.stdout.readline().decode().strip()
        if not line and proc.poll() is not None:
            errors.seek(0)
            err = errors.read().decode(errors="replace")
            kind = _PortTaken if "Address already in use" in err else OSError
            raise kind(f"the meshcat server did not start: {err.strip()[-400:]}")
        if "=" in line:
            k, v = line.split("=", 1)
            urls[k] = v
    return Server(proc, urls["zmq_url"], urls["web_url"])


def bridge_class() -> type:
    """meshcat's ``ZMQWebSocketBridge`` with its web server bound to the bridge's host."""
    import tornado.web
    from meshcat.servers import zmqserver as zs

    class BoundApplication(tornado.web.Application):
        """A tornado app whose ``listen`` binds one address (meshcat passes none)."""

        address = DEFAULT_HOST

        def listen(self, port: int, address: str | None = None, **kwargs):
            return super().listen(port, address=self.address, **kwargs)

    class BoundBridge(zs.ZMQWebSocketBridge):
        """The bridge with meshcat's two routes on a :class:`BoundApplication`."""

        def make_app(self) -> tornado.web.Application:
            app = BoundApplication([
                (r"/static/(.*)", zs.StaticFileHandlerNoCache,
                 {"path": zs.VIEWER_ROOT, "default_filename": zs.VIEWER_HTML}),
                (r"/", zs.WebSocketHandler, {"bridge": self}),
            ])
            app.address = self.host
            return app

    return BoundBridge


def main() -> int:
    """Run the server until SIGTERM (or until the parent process is gone)."""
    import tornado.ioloop

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--zmq-port", type=int, required=True)
    ap.add_argument("--host", default=DEFAULT_HOST, help="address of the web server")
    ap.add_argument("--parent", type=int, help="stop when this process is no longer the parent")
    a = ap.parse_args()
    try:
        bridge = bridge_class()(zmq_url=f"tcp://127.0.0.1:{a.zmq_port}", host=a.host,
                                port=a.port)
    except OSError as exc:
        print(f"cannot listen on {a.host} port {a.port} (ZeroMQ 127.0.0.1:{a.zmq_port}): {exc}",
              file=sys.stderr)
        return 1
    bridge.web_url = web_url(a.host, a.port)  # what the server reports when asked
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    signal.signal(signal.SIGTERM, lambda *_: bridge.ioloop.add_callback_from_signal(
        bridge.ioloop.stop))
    if a.parent is not None:
        def orphaned() -> None:
            if os.getppid() != a.parent:
                bridge.ioloop.stop()
        tornado.ioloop.PeriodicCallback(orphaned, 1000).start()
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
