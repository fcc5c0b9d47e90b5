"""The flightloop bus: Eclipse Zenoh sessions, key expressions and node presence.

Every node opens its session with :func:`open_session`. Nodes run in Zenoh *peer* mode with
multicast scouting off, so nothing leaves the machine unless asked: the first node to start
listens on the bus endpoint (loopback by default), later nodes connect to it (peers retry in the
background until it appears) and each listens on an ephemeral port of its own, through which
gossip scouting links every pair of nodes. Nodes of one run meet under ``flightloop/<run>/<topic>``.

Each node announces itself with a liveliness token ``flightloop/<run>/@node/<name>``; a node that
must not start before another (the sim waiting for its recorder) calls :func:`wait_for_nodes`.
A node declares its subscribers before its token, so seeing the token means its subscribers are in
place.
"""

from __future__ import annotations

import json
import re
import socket
import time
from collections.abc import Callable, Iterable

import msgspec
import zenoh

from simulator.messages import COMMANDS, CommandReply

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
"""Where the first node listens and the others connect: Zenoh's default port, on loopback only."""

DEFAULT_RUN = "live"

_RUN_NAME = re.compile(r"^[A-Za-z0-9_-]{1,64}$")
_ENDPOINT = re.compile(r"^(tcp|udp|quic|tls)/[^/]+:\d{1,5}$")


class BusError(Exception):
    """The bus could not be opened or used (bad endpoint, run name, or a node that never came)."""


def check_run_name(run: str) -> str:
    """Return ``run`` if it is a valid run name (letters, digits, ``_``, ``-``), else raise BusError."""
    if not _RUN_NAME.match(run):
        raise BusError(f"bad run name {run!r}: use 1-64 letters, digits, '_' or '-'")
    return run


def key(run: str, topic: str) -> str:
    """The key expression of a topic of a run: ``flightloop/<run>/<topic>``."""
    return f"flightloop/{run}/{topic}"


def node_key(run: str, node: str) -> str:
    """The liveliness key by which a node of a run announces itself."""
    return f"flightloop/{run}/@node/{node}"


def _config(listen: Iterable[str], connect: Iterable[str]) -> zenoh.Config:
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps(list(listen)))
    config.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return config


def _own_listener(endpoint: str) -> str:
    """Where a connecting node listens, so that peers can link to it directly: an ephemeral port
    on loopback for a loopback bus, on every interface for a bus the user put on a network.

    Zenoh peers do not forward for each other: without its own listener a node that connects to the
    first node would hear that node only, and never a third one (a cockpit's pilot input, say).
    """
    protocol, address = endpoint.split("/", 1)
    host = address.rsplit(":", 1)[0]
    local = host in ("localhost", "[::1]") or host.startswith("127.")
    return f"{protocol}/{host if local else '0.0.0.0'}:0"


def open_session(endpoint: str = DEFAULT_ENDPOINT) -> zenoh.Session:
    """Open a peer session on the bus at ``endpoint`` (e.g. ``tcp/127.0.0.1:7447``).

    Listens on the endpoint if it is free (this node is the first of the bus), otherwise connects to
    the node that listens there, and listens on an ephemeral port of its own so that gossip links
    every pair of nodes directly. Raises BusError for a malformed endpoint.
    """
    if not _ENDPOINT.match(endpoint):
        raise BusError(f"bad bus endpoint {endpoint!r}: expected e.g. {DEFAULT_ENDPOINT}")
    try:
        return zenoh.open(_config(listen=[endpoint], connect=[]))
    except zenoh.ZError as listen_error:
        if "in use" not in str(listen_error).lower():
            raise BusError(f"cannot listen on bus endpoint {endpoint}: {listen_error}") from None
    try:
        return zenoh.open(_config(listen=[_own_listener(endpoint)], connect=[endpoint]))
    except zenoh.ZError as error:
        raise BusError(f"cannot connect to bus endpoint {endpoint}: {error}") from None


def announce(session: zenoh.Session, run: str, node: str) -> zenoh.LivelinessToken:
    """Declare this node present on the run; keep the returned token alive as long as the node runs."""
    return session.liveliness().declare_token(node_key(run, node))


def nodes_present(session: zenoh.Session, run: str) -> set[str]:
    """Names of the nodes of ``run`` whose liveliness tokens are visible now."""
    replies = session.liveliness().get(node_key(run, "*"), timeout=1.0)
    names = set()
    for reply in replies:
        if reply.ok is not None:
            names.add(str(reply.ok.key_expr).rsplit("/", 1)[-1])
    return names


def wait_for_nodes(
    session: zenoh.Session,
    run: str,
    nodes: Iterable[str],
    timeout_s: float,
    give_up: Callable[[], str | None] = lambda: None,
) -> None:
    """Block until every named node of ``run`` is present; raise BusError naming the missing ones.

    ``give_up`` is polled while waiting; a non-empty string it returns aborts the wait with that reason.
    """
    wanted = set(nodes)
    deadline = time.monotonic() + timeout_s
    while True:
        missing = wanted - nodes_present(session, run)
        if not missing:
            return
        reason = give_up()
        if reason:
            raise BusError(reason)
        if time.monotonic() > deadline:
            raise BusError(f"node(s) {', '.join(sorted(missing))} did not join run {run!r} in {timeout_s} s")
        time.sleep(0.05)


CommandHandler = Callable[[msgspec.Struct | None], CommandReply]
"""Answers one run-control command: takes the validated request (None for commands without one)."""


def command_key(run: str, name: str) -> str:
    """The key expression of a run-control command: ``flightloop/<run>/cmd/<name>``."""
    return key(run, f"cmd/{name}")


def serve_commands(
    session: zenoh.Session, run: str, handlers: dict[str, CommandHandler]
) -> list[zenoh.Queryable]:
    """Answer the run-control commands in ``handlers`` (names from ``messages.COMMANDS``) on ``run``.

    Each query's payload is validated as the command's request type; a bad request, or a ValueError
    from the handler, is answered ``{"ok": false, "error": ...}`` naming the command and the problem.
    Keep the returned queryables alive as long as the node answers.
    """

    def answer(name: str) -> Callable[[zenoh.Query], None]:
        request_type = COMMANDS[name]

        def on_query(query: zenoh.Query) -> None:
            try:
                payload = query.payload.to_bytes() if query.payload is not None else b""
                request = None if request_type is None else msgspec.json.decode(payload, type=request_type)
                reply = handlers[name](request)
            except (msgspec.DecodeError, msgspec.ValidationError, ValueError) as error:
                reply = CommandReply(ok=False, error=f"{name}: {error}")
            query.reply(query.key_expr, msgspec.json.encode(reply))

        return on_query

    return [session.declare_queryable(command_key(run, name), answer(name)) for name in handlers]


def send_command(
    session: zenoh.Session,
    run: str,
    name: str,
    request: msgspec.Struct | None = None,
    timeout_s: float = 5.0,
) -> CommandReply:
    """Send a run-control command and return the reply; raise BusError if no node answers it."""
    if name not in COMMANDS:
        raise BusError(f"unknown command {name!r}; commands: {', '.join(COMMANDS)}")
    payload = None if request is None else msgspec.json.encode(request)
    for reply in session.get(command_key(run, name), payload=payload, timeout=timeout_s):
        if reply.ok is not None:
            return msgspec.json.decode(reply.ok.payload.to_bytes(), type=CommandReply)
    raise BusError(f"no node of run {run!r} answered {name!r} within {timeout_s:g} s")


class ListenError(OSError):
    """A server cannot listen where it was asked to; the message says where and why."""


def check_can_listen(host: str, port: int, what: str) -> None:
    """Raise ListenError unless a TCP server (``what``, for the message: e.g. "the 3D view") can listen
    on ``host``:``port`` now.

    Binds (and closes) a socket on every address ``host`` resolves to, as asyncio's ``create_server``
    (viser's server) will: ``SO_REUSEADDR`` set, IPv6 sockets IPv6-only, address families this machine
    cannot make a socket of skipped. A port in use, out of 0-65535, or a host that is not one of this
    machine's addresses or does not resolve is an error. Port 0 (any free port) always passes the port
    test.
    """
    where = f"cannot serve {what} on {host}:{port}"
    if not 0 <= port <= 65535:
        raise ListenError(f"{where}: port must be 0-65535")
    try:
        addresses = set(
            socket.getaddrinfo(host or None, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
        )
    except socket.gaierror as error:
        raise ListenError(f"{where}: {error.strerror}") from None
    for family, kind, proto, _, address in addresses:
        try:
            probe = socket.socket(family, kind, proto)
        except OSError:
            continue  # a family this machine lacks (no IPv6, say): asyncio skips it too
        with probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            if family == socket.AF_INET6:
                probe.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 1)
            try:
                probe.bind(address)
            except OSError as error:
                raise ListenError(f"{where}: {error.strerror or error}") from None
