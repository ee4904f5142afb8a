"""What scope_page.py and scope_slow.py share: the daemon's status and `armctl scope` started on
a free port of 127.0.0.1."""
import json
import os
import re
import subprocess
import sys


def fail(message):
    print("FAIL: " + message, file=sys.stderr)
    sys.exit(1)


def status(bin_dir, sock):
    """The daemon's status, {} while it does not answer."""
    out = subprocess.run([f"{bin_dir}/armctl", "status", "--json", "--socket", sock],
                         capture_output=True, text=True, check=False)
    return json.loads(out.stdout) if out.returncode == 0 else {}


def start_scope(bin_dir, sock, work):
    """(process, port, token file) of `armctl scope` once it has printed its URL; its stderr in
    work/scope.err."""
    token_file = os.path.join(work, "scope.token")
    err = os.path.join(work, "scope.err")
    proc = subprocess.Popen([f"{bin_dir}/armctl", "scope", "--socket", sock, "--listen",
                             "127.0.0.1:0", "--token-file", token_file],
                            stdout=subprocess.PIPE, stderr=open(err, "w"), text=True)
    for line in proc.stdout:
        m = re.search(r"open http://127\.0\.0\.1:(\d+)/", line)
        if m:
            return proc, int(m.group(1)), token_file
    fail("armctl scope printed no URL: " + open(err).read())
