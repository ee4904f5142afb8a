#!/usr/bin/env python3
"""The daemon's control socket, as the tests speak it: one request, one reply line.

  armctl_socket.py SOCKET REQUEST [TIMEOUT_S]   sends REQUEST (a line is added if it has none)
                                                and prints the first reply line

As a module: connect(path), ask(path, payload) -> the reply parsed, read_lines(sock, n),
flood(path, payload, count).
"""
import json
import socket
import sys


def connect(path, timeout=5.0, blocking=True):
    s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    s.connect(path)
    if blocking:
        s.settimeout(timeout)
    else:
        s.setblocking(False)
    return s


def flood(path, payload, count):
    """A connection that has sent payload count times in one write, as much as the socket took,
    and reads nothing."""
    s = connect(path, blocking=False)
    try:
        s.send(payload * count)
    except BlockingIOError:
        pass
    return s


def read_lines(s, count=1):
    """The bytes up to the count-th newline (fewer where the daemon hangs up first); count None:
    all until the daemon hangs up."""
    data = b""
    while count is None or data.count(b"\n") < count:
        chunk = s.recv(65536)
        if not chunk:
            break
        data += chunk
    return data


def ask_raw(path, payload, timeout=5.0):
    """The first reply line to payload (bytes), undecoded."""
    if not payload.endswith(b"\n"):
        payload += b"\n"
    s = connect(path, timeout)
    try:
        s.sendall(payload)
        return read_lines(s).split(b"\n", 1)[0]
    finally:
        s.close()


def ask(path, payload, timeout=5.0):
    """The first reply line to payload (bytes or a dict), parsed."""
    if isinstance(payload, dict):
        payload = json.dumps(payload).encode()
    return json.loads(ask_raw(path, payload, timeout).decode())


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    timeout = float(argv[2]) if len(argv) == 3 else 5.0
    print(ask_raw(argv[0], argv[1].encode(), timeout).decode())


if __name__ == "__main__":
    main(sys.argv[1:])
