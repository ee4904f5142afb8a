"""armctl scope end to end (run by scope.sh): the page in a real headless Chromium against the sim
daemon. The plots receive data; a screenshot of the expected size that is not blank is kept as
an artifact; start and stop from the page move the daemon; a gains edit is applied and a bad one
refused with the validator's words; and without the token, from another origin or under another
Host name, every control request is refused (403).

  /usr/bin/python3 scope_page.py BIN SOCKET CONFIG WORK_DIR ARTIFACT.png
"""
import base64
import glob
import json
import os
import re
import stat
import subprocess
import sys
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from cdp import Chromium, png_size_and_colours  # noqa: E402
import scope_client  # noqa: E402
from scope_client import fail  # noqa: E402

BIN, SOCK, CONFIG, WORK, ARTIFACT = sys.argv[1:6]
WIDTH, HEIGHT = 1400, 1100


def wait_for(what, predicate, seconds=60, why=None):
    """predicate's value once true; fails after seconds, saying what why() reports then."""
    deadline = time.time() + seconds
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    fail("timed out waiting for " + what + (f" ({why()})" if why else ""))


def status():
    return scope_client.status(BIN, SOCK)


def start_scope():
    proc, port, token_file = scope_client.start_scope(BIN, SOCK, WORK)
    mode = stat.S_IMODE(os.stat(token_file).st_mode)
    if mode != 0o640:
        fail(f"token file mode {oct(mode)}, not 0640")
    with open(token_file) as f:
        token = f.read().strip()
    if not re.fullmatch(r"[0-9a-f]{64}", token):
        fail("token is not 64 hex digits: " + token)
    return proc, port, token


def http(port, path, body=None, headers=None):
    """(status, parsed JSON or text) of one request to the scope."""
    req = urllib.request.Request(f"http://127.0.0.1:{port}{path}",
                                 data=None if body is None else json.dumps(body).encode()
                                 if not isinstance(body, bytes) else body,
                                 headers=headers or {}, method="GET" if body is None else "POST")
    try:
        with urllib.request.urlopen(req, timeout=15) as r:
            code, text = r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        code, text = e.code, e.read().decode()
    try:
        return code, json.loads(text)
    except ValueError:
        return code, text


def check_refusals(port, token):
    before = status()
    code, _ = http(port, "/")
    if code != 200:
        fail(f"GET / answered {code}")
    for cmd in ("start", "stop", "release", "clear-fault"):
        for headers in ({}, {"X-Armctl-Token": "0" * 64}, {"Authorization": "Bearer wrong"}):
            code, reply = http(port, "/api/command", {"cmd": cmd}, headers)
            if code != 403:
                fail(f"{cmd} with {headers or 'no token'} answered {code}: {reply}")
    code, _ = http(port, "/api/gains", {"gains": {"Ko": [1, 1]}})
    if code != 403:
        fail(f"a gains apply without the token answered {code}")
    ok = {"X-Armctl-Token": token}
    code, reply = http(port, "/api/command", {"cmd": "stop"},
                       {**ok, "Origin": "http://evil.example"})
    if code != 403:
        fail(f"a POST from a foreign Origin answered {code}: {reply}")
    code, reply = http(port, "/api/status", None, {"Host": f"evil.example:{port}"})
    if code != 403:
        fail(f"a GET under a foreign Host answered {code}: {reply}")
    code, reply = http(port, "/api/command", {"cmd": "stop"}, {**ok, "Host": f"evil.example:{port}"})
    if code != 403:
        fail(f"a POST under a foreign Host answered {code}: {reply}")
    code, _ = http(port, "/api/gains", b"x" * (70 * 1024), {**ok, "Content-Type": "text/plain"})
    if code != 413:
        fail(f"a 70 KiB body answered {code}, not 413")
    after = status()
    if after.get("state") != before.get("state") or after.get("gains") != before.get("gains"):
        fail(f"a refused request changed the daemon: {before.get('state')} -> {after.get('state')}")
    print("ok: no token, a wrong token, a foreign Origin or Host: 403, nothing changed")


def check_data(page):
    wait_for("the page to connect", lambda: page.evaluate(
        "!!window.armctlScope && armctlScope.connected"))
    n0 = wait_for("frames", lambda: page.evaluate("armctlScope.t.length") > 50 and
                  page.evaluate("armctlScope.t.length"))
    draws0 = page.evaluate("armctlScope.draws")
    time.sleep(1.5)
    n1, draws1 = page.evaluate("armctlScope.t.length"), page.evaluate("armctlScope.draws")
    if n1 <= n0 + 50 or draws1 <= draws0:
        fail(f"the plots are not fed: {n0} -> {n1} frames, {draws0} -> {draws1} draws")
    y = page.evaluate("armctlScope.data.y1.slice(-5)")
    if not all(isinstance(v, (int, float)) and 0 < abs(v) < 0.3 for v in y):
        fail(f"y1 is not a tip position: {y}")
    if page.evaluate("errorsChart.numRows()") < 50 or page.evaluate("voltagesChart.numRows()") < 50:
        fail("the dygraphs hold no rows")
    wait_for("the state on the page", lambda: page.evaluate(
        "document.getElementById('state').textContent") == "Running")
    if not page.evaluate("Array.isArray(armctlScope.uMax)"):
        fail("the page has no voltage limit")
    print(f"ok: the plots receive data ({n0} -> {n1} frames in 1.5 s)")


def check_screenshot(page):
    page.send("Emulation.setDeviceMetricsOverride", width=WIDTH, height=HEIGHT,
              deviceScaleFactor=1, mobile=False)
    time.sleep(1.0)
    png = base64.b64decode(page.send("Page.captureScreenshot", format="png")["data"])
    os.makedirs(os.path.dirname(ARTIFACT), exist_ok=True)
    with open(ARTIFACT, "wb") as f:
        f.write(png)
    width, height, colours = png_size_and_colours(png)
    if (width, height) != (WIDTH, HEIGHT):
        fail(f"screenshot {width}x{height}, not {WIDTH}x{HEIGHT}")
    if colours < 8:
        fail(f"the screenshot is blank ({colours} colours)")
    print(f"ok: screenshot {width}x{height}, {colours}+ colours: {ARTIFACT}")


def click(page, element_id):
    page.evaluate(f"document.getElementById('{element_id}').click()")


def check_start_stop(page):
    wait_for("the buttons enabled", lambda: not page.evaluate(
        "document.getElementById('btn-stop').disabled"))
    click(page, "btn-stop")
    wait_for("Holding after stop", lambda: status().get("state") == "Holding")
    click(page, "btn-start")
    wait_for("Running after start", lambda: status().get("state") == "Running",
             why=lambda: f"state {status().get('state')}, the page says: {reply_text(page)!r}")
    print("ok: stop and start from the page move the daemon")


def set_gain(page, key, joint, value):
    page.evaluate(f"""(() => {{ const i = document.getElementById('gain-{key}-{joint}');
        i.value = '{value}'; i.dispatchEvent(new Event('input')); }})()""")


def reply_text(page):
    return page.evaluate("document.getElementById('reply').textContent")


def check_gains(page):
    wait_for("the gains editor", lambda: page.evaluate("!!document.getElementById('gain-Ko-0')"))
    before = status()
    page.evaluate("document.getElementById('reply').textContent = ''")
    set_gain(page, "Ko", 0, 11)
    click(page, "gains-apply")
    said = lambda: f"the page says: {reply_text(page)!r}"  # noqa: E731
    wait_for("the new gains in force", lambda: status().get("gains", {}).get("Ko") == [11.0, 6.0],
             why=said)
    wait_for("the page's reply", lambda: "applied" in reply_text(page), why=said)
    written = glob.glob(os.path.join(os.path.dirname(CONFIG), "*.gains-*.yaml"))
    if len(written) != 1 or status().get("config_file") != written[0]:
        fail(f"the gains file: {written}, config_file {status().get('config_file')}")
    if status().get("config_hash") == before.get("config_hash"):
        fail("the config hash did not change")
    print(f"ok: a gains edit is applied ({reply_text(page)!r})")
    applied = status()
    set_gain(page, "Ko", 1, -2)
    click(page, "gains-apply")
    wait_for("the refusal on the page", lambda: page.evaluate(
        "document.getElementById('reply').className") == "refused", why=said)
    why = reply_text(page)
    if "Ko" not in why or not re.search(r"line \d+|:\d+:\d+", why):
        fail(f"the refusal does not name the key and line: {why!r}")
    after = status()
    if after.get("gains") != applied.get("gains") or after.get("config_hash") != applied.get(
            "config_hash"):
        fail("a refused edit changed the daemon")
    if len(glob.glob(os.path.join(os.path.dirname(CONFIG), "*.gains-*.yaml"))) != 1:
        fail("a refused edit left a file")
    print(f"ok: a negative gain is refused, nothing changes ({why!r})")


def check_reconnect(page, daemon_pid):
    os.kill(daemon_pid, 9)
    wait_for("'disconnected'", lambda: page.evaluate(
        "document.getElementById('conn').textContent") == "disconnected")
    session = page.evaluate("armctlScope.session")
    with open(os.path.join(WORK, "err2"), "w") as err:
        daemon = subprocess.Popen([f"{BIN}/armctld", "--config", CONFIG],
                                  stdout=subprocess.DEVNULL, stderr=err)
    try:
        wait_for("'connected' again", lambda: page.evaluate(
            "document.getElementById('conn').textContent") == "connected", 90)
        wait_for("frames of the new daemon", lambda: page.evaluate(
            f"armctlScope.session !== {session} && armctlScope.t.length > 20"))
    finally:
        daemon.kill()
        daemon.wait()
    print("ok: the page says disconnected while the daemon is away, and reconnects")


def main():
    daemon_pid = int(os.environ["DPID"])
    scope, port, token = start_scope()
    page = None
    try:
        check_refusals(port, token)
        page = Chromium(f"http://127.0.0.1:{port}/?token={token}", os.path.join(WORK, "chrome"),
                        WIDTH, HEIGHT)
        check_data(page)
        check_screenshot(page)
        check_start_stop(page)
        check_gains(page)
        check_reconnect(page, daemon_pid)
    finally:
        if page:
            page.close()
        scope.terminate()
        try:
            scope.wait(10)
        except subprocess.TimeoutExpired:
            scope.kill()
            fail("armctl scope did not stop on SIGTERM")
    if scope.returncode != 0:
        fail(f"armctl scope exited {scope.returncode}")
    print("ok: armctl scope stops on SIGTERM")


main()
