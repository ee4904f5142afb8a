"""armctl scope against slow connections (run by scope_slow.sh): while 40 connections trickle
header lines and never end their head (more than cpp-httplib's 8 threads, more than the scope's
caps), and one sends header lines without end, a status and the stop from the page's endpoint
are answered within a bound, the stop reaches the daemon, the endless one is cut off at the
head's bound and the scope's memory stays bounded.

  python3 scope_slow.py BIN SOCKET WORK_DIR
"""
import json
import os
import re
import socket
import sys
import threading
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scope_client  # noqa: E402
from scope_client import fail  # noqa: E402

BIN, SOCK, WORK = sys.argv[1:4]
ANSWER_WITHIN_S = 20  # generous for a loaded machine; without the fix nothing comes at all


def status():
    return scope_client.status(BIN, SOCK)


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        return int(re.search(r"VmRSS:\s+(\d+)", f.read()).group(1))


def start_scope():
    proc, port, token_file = scope_client.start_scope(BIN, SOCK, WORK)
    with open(token_file) as f:
        return proc, port, f.read().strip()


def request(port, path, body=None, token=None):
    headers = {"X-Armctl-Token": token, "Content-Type": "application/json"} if token else {}
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}",
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers=headers, method="GET" if body is None else "POST")
    began = time.time()
    try:
        with urllib.request.urlopen(req, timeout=ANSWER_WITHIN_S) as r:
            return r.status, json.loads(r.read()), time.time() - began
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(), time.time() - began
    except OSError as e:
        fail(f"{path}: no answer within {ANSWER_WITHIN_S} s ({e})")


def trickle(port, stop):
    """40 heads that never end, a header line every 0.5 s each, reopened when closed."""
    conns = {}
    while not stop.is_set():
        for i in range(40):
            if i not in conns:
                try:
                    conns[i] = socket.create_connection(("127.0.0.1", port), timeout=2)
                    conns[i].sendall(b"GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\n")
                except OSError:
                    conns.pop(i, None)
                    continue
            try:
                conns[i].sendall(b"X-Slow: 1\r\n")
            except OSError:
                conns.pop(i).close()
        stop.wait(0.5)
    for c in conns.values():
        c.close()


def endless_head(port):
    """Header lines without end: bytes the scope took before it cut the connection off."""
    s = socket.create_connection(("127.0.0.1", port), timeout=10)
    s.sendall(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\n")
    line = b"X-Filler: " + b"x" * 1000 + b"\r\n"
    sent = 0
    try:
        while sent < 300 * 1024 * 1024:
            s.sendall(line)
            sent += len(line)
    except OSError:
        pass
    s.close()
    return sent


def main():
    scope, port, token = start_scope()
    try:
        code, _, _ = request(port, "/api/status")
        if code != 200:
            fail(f"status answered {code} before any slow connection")
        rss0 = rss_kib(scope.pid)
        stop = threading.Event()
        slow = threading.Thread(target=trickle, args=(port, stop))
        slow.start()
        try:
            time.sleep(3)  # the slow ones in place, past cpp-httplib's 2 s between their lines
            sent = endless_head(port)
            if sent >= 64 * 1024 * 1024:
                fail(f"the scope took {sent >> 20} MiB of one request's head")
            grown = rss_kib(scope.pid) - rss0
            if grown > 32 * 1024:
                fail(f"the scope grew by {grown >> 10} MiB")
            code, reply, took = request(port, "/api/status")
            if code != 200:
                fail(f"status answered {code}: {reply}")
            code, reply, stop_took = request(port, "/api/command", {"cmd": "stop"}, token)
            if code != 200 or not reply.get("ok"):
                fail(f"the stop answered {code}: {reply}")
        finally:
            stop.set()
            slow.join()
        deadline = time.time() + 30
        while status().get("state") not in ("Stopping", "Holding"):
            if time.time() > deadline:
                fail(f"the daemon did not stop: {status().get('state')}")
            time.sleep(0.1)
        print(f"ok: under 40 slow heads and one endless one ({sent >> 10} KiB taken, RSS "
              f"+{grown >> 10} MiB), status in {took:.2f} s and the stop in {stop_took:.2f} s")
    finally:
        scope.terminate()
        scope.wait(10)


main()
