#!/usr/bin/env python3
"""The tuner in a real browser: `smcbench tuner --out tuner.html`, opened from file:// in
headless Chromium and driven over the DevTools protocol (a minimal stdlib websocket client
below, no packages). For three hashes every data-value in the page must equal, as text, the
value `smcbench run --json --controller C --set k=v ...` prints for the same state. Then a
slider is moved (the update and the hash are checked against the CLI again), invalid values
are fed (the CLI's message must appear beside the field, the last valid numbers stay), the
"download scenario" button saves a TOML that `smcbench compare --scenario` reproduces the
page's numbers from, and a screenshot is saved.

Last, a page for a scenario named with every control character and markup breakers is
opened with links holding a quote in a key: it must start, show the name as text, and keep
it exact in its script (`--hostile-only` runs just that part).

    .ci/tuner-test.py path/to/smcbench [--screenshot docs/tuner.png] [--hostile-only]
"""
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

EXE = os.path.abspath(sys.argv[1])
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
WORK = tempfile.mkdtemp(prefix="tuner-test-")
SHOT = os.path.join(WORK, "tuner.png")
if "--screenshot" in sys.argv:
    SHOT = os.path.abspath(sys.argv[sys.argv.index("--screenshot") + 1])
HASHES = [
    "",
    "controller.beta2=0.3&sensor.noise_std=0&seed=7",
    "controllers=tsm,es-sosmc,sosmc,pd&disturbance.constant=0.4&plant.lag=0.002"
    "&estimator.cutoff=500&controller.detector=adaptive&disturbance.random=0.2&seed=3",
    "plant.kind=dc-motor&dc_motor.inductance=0.002&seed=2",
]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


# ---------------------------------------------------------------- websocket + DevTools
class WebSocket:
    def __init__(self, url):
        assert url.startswith("ws://")
        hostport, path = url[5:].split("/", 1)
        host, port = hostport.split(":")
        self.sock = socket.create_connection((host, int(port)), timeout=60)
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall((f"GET /{path} HTTP/1.1\r\nHost: {hostport}\r\nUpgrade: websocket\r\n"
                           f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\n"
                           "Sec-WebSocket-Version: 13\r\n\r\n").encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(1)
            if not chunk:
                raise RuntimeError("websocket handshake failed")
            head += chunk
        if b" 101 " not in head.split(b"\r\n")[0]:
            raise RuntimeError("websocket handshake refused: " + head.decode(errors="replace"))

    def send(self, text):
        data = text.encode()
        mask = os.urandom(4)
        n = len(data)
        if n < 126:
            header = struct.pack("!BB", 0x81, 0x80 | n)
        elif n < 65536:
            header = struct.pack("!BBH", 0x81, 0x80 | 126, n)
        else:
            header = struct.pack("!BBQ", 0x81, 0x80 | 127, n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(data))
        self.sock.sendall(header + mask + masked)

    def _exact(self, n):
        buf = bytearray()
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise RuntimeError("websocket closed")
            buf += chunk
        return bytes(buf)

    def recv(self):
        message = b""
        while True:
            b0, b1 = self._exact(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._exact(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._exact(8))[0]
            payload = self._exact(n)
            opcode = b0 & 0x0F
            if opcode == 8:
                raise RuntimeError("websocket closed by the browser")
            if opcode in (0, 1, 2):
                message += payload
                if b0 & 0x80:
                    return message.decode()


class DevTools:
    def __init__(self, ws):
        self.ws, self.next_id = ws, 0

    def call(self, method, **params):
        self.next_id += 1
        my = self.next_id
        self.ws.send(json.dumps({"id": my, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my:
                if "error" in msg:
                    raise RuntimeError(f"{method}: {msg['error']}")
                return msg["result"]

    def js(self, expr):
        r = self.call("Runtime.evaluate", expression=expr, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in r:
            raise RuntimeError(f"page script failed: {expr[:80]}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def navigate(self, url):
        self.call("Page.navigate", url=url)

    def wait(self, expr, what, timeout=60):
        end = time.time() + timeout
        while time.time() < end:
            if self.js(expr):
                return True
            time.sleep(0.05)
        raise RuntimeError("timed out waiting for " + what)


class BiDi(DevTools):
    """The same calls over WebDriver BiDi (Firefox)."""

    def __init__(self, ws):
        super().__init__(ws)
        self.call("session.new", capabilities={})
        self.context = self.call("browsingContext.getTree")["contexts"][0]["context"]

    def call(self, method, **params):
        self.next_id += 1
        my = self.next_id
        self.ws.send(json.dumps({"id": my, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv())
            if msg.get("id") == my:
                if msg.get("type") == "error":
                    raise RuntimeError(f"{method}: {msg.get('error')}: {msg.get('message')}")
                return msg["result"]

    def js(self, expr):
        r = self.call("script.evaluate", expression=expr, awaitPromise=True,
                      target={"context": self.context})
        if r.get("type") != "success":
            raise RuntimeError(f"page script failed: {expr[:80]}: {r}")
        return r["result"].get("value")

    def navigate(self, url):
        self.call("browsingContext.navigate", context=self.context, url=url, wait="complete")


# ---------------------------------------------------------------- CLI side
class Num(str):
    """A JSON number kept as its text."""


def scalars(obj, prefix=""):
    out = {}
    for k, v in obj.items():
        key = prefix + k
        if isinstance(v, dict):
            out.update(scalars(v, key + "."))
        elif isinstance(v, Num):
            out[key] = str(v)
        elif v is None:
            out[key] = "null"
        elif isinstance(v, bool):
            out[key] = "true" if v else "false"
    return out


def parse(text):
    return json.loads(text, parse_float=Num, parse_int=Num)


def split_hash(h):
    controllers, sets = ["tsm", "es-sosmc"], []
    for part in filter(None, h.split("&")):
        k, v = part.split("=", 1)
        if k == "controllers":
            controllers = v.split(",")
        else:
            sets += ["--set", f"{k}={urllib.request.unquote(v)}"]
    return controllers, sets


def cli_run(controller, sets):
    p = subprocess.run([EXE, "run", "--json", "--controller", controller, *sets],
                       capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        raise RuntimeError(f"smcbench run failed: {p.stderr}")
    s = parse(p.stdout)
    s.pop("scenario")
    return scalars(s)


def cli_error(sets):
    p = subprocess.run([EXE, "run", "--json", *sets], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2, p
    return p.stderr.strip().removeprefix("smcbench: error: ")


# ---------------------------------------------------------------- page side
READ_VALUES = """JSON.stringify([...document.querySelectorAll('[data-value]')].map(
  e => [e.dataset.controller, e.dataset.metric, e.dataset.value]))"""


def page_values(dt):
    out = {}
    for c, m, v in json.loads(dt.js(READ_VALUES)):
        out.setdefault(c, {})[m] = v
    return out


def compare_with_cli(values, controllers, sets, label):
    check(sorted(values) == sorted(controllers), f"{label}: controllers shown {sorted(values)}")
    n = 0
    for c in controllers:
        cli = cli_run(c, sets)
        page = values.get(c, {})
        check(set(page) == set(cli),
              f"{label} {c}: metric sets differ: page-only {set(page) - set(cli)}, "
              f"CLI-only {set(cli) - set(page)}")
        for m, v in cli.items():
            n += 1
            check(page.get(m) == v, f"{label} {c} {m}: page {page.get(m)!r} != CLI {v!r}")
    return n


def load(dt, url, h):
    dt.navigate("about:blank")
    time.sleep(0.2)
    dt.navigate(url + ("#" + h if h else ""))
    dt.wait("document.body && document.body.dataset.ready === 'true' && "
            "document.body.dataset.valid === 'true'", "the page to compute")


def edit(dt, selector, value):
    before = int(dt.js("document.body.dataset.computed"))
    dt.js(f"""(() => {{ const e = document.querySelector({json.dumps(selector)});
      e.value = {json.dumps(value)}; e.dispatchEvent(new Event('input', {{bubbles: true}})); }})()""")
    dt.wait(f"Number(document.body.dataset.computed) > {before}", "the page to recompute")


# the bound on an edit's recompute (median of five) [ms]: ten times the interactive budget
# of 100 ms, so that only a real regression (a hang, a quadratic path), not the load of CI's
# other lane, fails it; the times themselves are printed
RECOMPUTE_LIMIT_MS = 1000


def checks(dt, url, name, full):
    """The page in one browser: three hashes against the CLI, a slider, invalid values; with
    `full` also the scenario download and the screenshot."""
    print(f"== {name}")
    total = 0
    for h in HASHES:
        load(dt, url, h)
        controllers, sets = split_hash(h)
        total += compare_with_cli(page_values(dt), controllers, sets, f"hash #{h}")
        check(dt.js("document.body.dataset.hash") == h, f"hash #{h}: restored as "
              f"{dt.js('document.body.dataset.hash')!r}")
        # the plant's own group shows, the other plants' are hidden
        kind = next((p.split("=", 1)[1] for p in h.split("&") if p.startswith("plant.kind=")),
                    "voice-coil")
        shown = json.loads(dt.js("JSON.stringify([...document.querySelectorAll('fieldset[data-plant]')]"
                                 ".filter((f) => !f.hidden).map((f) => f.dataset.plant))"))
        check(shown == [kind], f"hash #{h}: plant groups shown {shown}, want [{kind!r}]")
        if kind != "voice-coil":
            sel = dt.js("document.querySelector('select[data-key=\"plant.kind\"]').value")
            check(sel == kind, f"hash #{h}: the plant selector shows {sel!r}")
        first = float(dt.js("document.getElementById('runtime').dataset.ms"))
        # an edit's recompute: the median of five (the seed field, changed and put back),
        # after the page's first run (which may still run in the browser's baseline tier)
        seed = dt.js("document.querySelector('input[data-role=value][data-key=\"seed\"]').value")
        times = []
        for s in ["99", seed, "98", seed, "97"]:
            edit(dt, 'input[data-role=value][data-key="seed"]', s)
            times.append(float(dt.js("document.getElementById('runtime').dataset.ms")))
        median = sorted(times)[2]
        print(f"hash #{h}: {len(controllers)} controllers; first run {first:.1f} ms, "
              f"edits {', '.join(f'{t:.1f}' for t in times)} ms")
        # a measurement, not a speed test: CI runs the identification study and the Python
        # build beside this step, which can slow an edit past 100 ms (the interactive budget,
        # met on an idle machine); what fails is a recompute that no load explains
        check(median < RECOMPUTE_LIMIT_MS,
              f"hash #{h}: an edit's recompute takes {median} ms (>= {RECOMPUTE_LIMIT_MS} ms)")
    print(f"{total} data-values equal the CLI's JSON text over {len(HASHES)} hashes")

    # a slider: the update, the hash, and the CLI again
    load(dt, url, HASHES[1])
    old = page_values(dt)
    edit(dt, 'input[data-role=slider][data-key="controller.beta2"]', "0.2")
    h = dt.js("document.body.dataset.hash")
    check("controller.beta2=0.2" in h and "seed=7" in h, f"slider: hash is {h!r}")
    check(dt.js("location.hash") == "#" + h, f"slider: location.hash {dt.js('location.hash')!r}")
    new = page_values(dt)
    check(new["es-sosmc"]["energy"] != old["es-sosmc"]["energy"], "slider: energy unchanged")
    controllers, sets = split_hash(h)
    compare_with_cli(new, controllers, sets, "after the slider")
    ms = float(dt.js("document.getElementById('runtime').dataset.ms"))
    print(f"slider moved: hash #{h}, recomputed in {ms:.1f} ms")

    # invalid values: the CLI's message beside the field, the last valid numbers stay
    for key, bad, extra in [("controller.beta2", "0.95", []), ("plant.mass", "-1", []),
                            ("controller.beta1", "0.3", [])]:
        load(dt, url, h)
        edit(dt, f'input[data-role=value][data-key="{key}"]', bad)
        check(dt.js("document.body.dataset.valid") == "false", f"{key}={bad}: accepted")
        shown = dt.js(f"document.querySelector('[data-error-for=\"{key}\"]').textContent")
        if key == "controller.beta1":
            # the CLI runs an inadmissible pair; the tuner refuses it with the design
            # check's message (eq. (14)), shown beside beta2
            shown = dt.js("document.querySelector('[data-error-for=\"controller.beta2\"]').textContent")
            check("eq. (14)" in shown, f"{key}={bad}: message {shown!r}")
        else:
            want = cli_error(sets + ["--set", f"{key}={bad}"])
            check(shown == want, f"{key}={bad}: page says {shown!r}, CLI says {want!r}")
        check(page_values(dt) == new, f"{key}={bad}: the last valid result changed")
        check(dt.js("document.body.dataset.hash") == h, f"{key}={bad}: the hash changed")
        print(f"{key}={bad}: {shown}")

    if full:
        # drag in the admissible triangle: real mouse events at the pixel of (0.9, 0.3)
        load(dt, url, h)
        x, y = json.loads(dt.js("""(() => { const c = document.getElementById('triangle');
          c.scrollIntoView({block: 'center'}); const r = c.getBoundingClientRect(); return JSON.stringify([r.left + tri.X(0.9), r.top + tri.Y(0.3)]); })()"""))
        before = int(dt.js("document.body.dataset.computed"))
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            dt.call("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left",
                    buttons=0 if kind == "mouseReleased" else 1, clickCount=1)
        dt.wait(f"Number(document.body.dataset.computed) > {before} && "
                "document.body.dataset.valid === 'true'", "the drag to recompute")
        dragged = dt.js("document.body.dataset.hash")
        check("controller.beta1=0.9" in dragged and "controller.beta2=0.3" in dragged,
              f"drag: hash is {dragged!r}")
        controllers, sets = split_hash(dragged)
        compare_with_cli(page_values(dt), controllers, sets, "after the drag")
        print(f"dragged the pair in the triangle: hash #{dragged}")

        # download scenario -> smcbench compare --scenario reproduces the numbers
        load(dt, url, h)
        downloads = os.path.join(WORK, "downloads")
        os.makedirs(downloads)
        dt.call("Browser.setDownloadBehavior", behavior="allow", downloadPath=downloads)
        dt.js("document.getElementById('download').click()")
        end = time.time() + 30
        while not [f for f in os.listdir(downloads) if f.endswith(".toml")]:
            if time.time() > end:
                raise RuntimeError("the scenario download did not arrive")
            time.sleep(0.1)
        time.sleep(0.3)
        toml = os.path.join(downloads, [f for f in os.listdir(downloads) if f.endswith(".toml")][0])
        out = os.path.join(WORK, "compare")
        p = subprocess.run([EXE, "compare", "--scenario", toml, "--json", "--no-robustness",
                            "--out", out], capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr
        runs = parse(p.stdout)["runs"]
        n = 0
        for c in ("tsm", "es-sosmc"):
            run = dict(runs[c])
            run.pop("scenario")
            for m, v in scalars(run).items():
                n += 1
                check(new[c].get(m) == v, f"download: compare {c} {m} = {v!r}, page {new[c].get(m)!r}")
        print(f"downloaded {os.path.basename(toml)}: smcbench compare --scenario reproduces "
              f"{n} values")

        # the screenshot (docs/tuner.png in the README comes from here)
        if SHOT:
            load(dt, url, "")
            height = dt.js("document.documentElement.scrollHeight")
            dt.call("Emulation.setDeviceMetricsOverride", width=1400, height=int(height),
                    deviceScaleFactor=1, mobile=False)
            dt.js("new Promise(r => { dispatchEvent(new Event('resize')); setTimeout(r, 300); })")
            png = dt.call("Page.captureScreenshot", format="png")["data"]
            os.makedirs(os.path.dirname(SHOT), exist_ok=True)
            with open(SHOT, "wb") as f:
                f.write(base64.b64decode(png))
            print(f"screenshot: {SHOT} (1400 x {height})")


# a scenario name with every C0 control, DEL, C1 controls and the markup breakers; the
# start-up links with a quote in a key and markup in a value (issue 22, class 6)
HOSTILE_NAME = ("x\x1b[31mRED\x07<!--<script>]]>&\"'</script>__VERSION__"
                + "".join(chr(c) for c in range(0x20)) + "\x7f\x85\x9b\u2028z")
STATUS = "(document.getElementById('status') || {}).textContent"
HOSTILE_HASHES = ["a%22=1", "a%22%5D=1&controller.beta2=%3C!--%3Cscript%3E", ""]


def visible(text):
    """The markup stand-ins of smcbench_report::escape::visible."""
    out = []
    for ch in text:
        c = ord(ch)
        if ch in "\t\n":
            out.append(ch)
        elif c < 0x20:
            out.append(chr(0x2400 + c))
        elif c == 0x7F:
            out.append("\u2421")
        elif 0x80 <= c <= 0x9F or c in (0xFFFE, 0xFFFF):
            out.append("\ufffd")
        else:
            out.append(ch)
    return "".join(out)


def hostile(dt):
    """A page for a hostile scenario name, opened with hostile links: it starts (not
    "loading…" for good), shows the name as text, and its script reads the exact name."""
    print("== hostile name and links")
    page = os.path.join(WORK, "hostile.html")
    toml_name = "".join(f"\\u{ord(c):04X}" if ord(c) < 0x20 or 0x7F <= ord(c) <= 0x9F
                        or c in "\"\\" else c for c in HOSTILE_NAME)
    p = subprocess.run([EXE, "tuner", "--set", f'name="{toml_name}"', "--out", page],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    url = "file://" + page
    for h in HOSTILE_HASHES:
        dt.navigate("about:blank")
        time.sleep(0.2)
        dt.navigate(url + ("#" + h if h else ""))
        try:
            dt.wait("document.body && (document.body.dataset.ready === 'true' || "
                    "document.body.dataset.failed === 'true')", f"#{h}: the page to start", 60)
        except RuntimeError as e:
            status = dt.js(STATUS)
            check(False, f"#{h}: {e}: status {status!r}")
            continue
        status = dt.js(STATUS)
        errors = dt.js("document.getElementById('errors').textContent")
        check(status != "loading…", f"#{h}: the page stays at loading…")
        check(dt.js("document.body.dataset.ready") == "true", f"#{h}: did not start: {status!r}")
        shown = dt.js("document.getElementById('scenario-name').textContent")
        check(shown == visible(HOSTILE_NAME), f"#{h}: the name shows as {shown!r}")
        title = dt.js("document.title")
        check(title.startswith("smcbench tuner: " + visible("x\x1b[31mRED\x07<!--<script>")),
              f"#{h}: title {title!r}")
        # the simulator in the page reads the exact name from the inlined base scenario
        read = dt.js("call(BASE, '').name")
        check(read == HOSTILE_NAME, f"#{h}: the page's scenario is named {read!r}")
        check(dt.js("document.querySelectorAll('script').length") == 2, f"#{h}: the name made a script element")
        if h.startswith("a%22"):
            check('a"' in errors and dt.js("document.body.dataset.valid") == "false",
                  f"#{h}: the unknown key a\" is not reported: {errors!r}")
        print(f"#{h}: started; status {status!r}; errors {errors[:100]!r}")


def firefox(url):
    """The same checks in headless Firefox over WebDriver BiDi, when Firefox is installed."""
    exe = shutil.which("firefox") or shutil.which("firefox-esr")
    if not exe:
        print("== Firefox: not installed, skipped")
        return
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    profile = os.path.join(WORK, "firefox-profile")
    os.makedirs(profile)
    browser = subprocess.Popen([exe, "--headless", "--no-remote", "--profile", profile,
                                f"--remote-debugging-port={port}", "--width=1400",
                                "--height=1000", "about:blank"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        end = time.time() + 90
        while True:
            try:
                ws = WebSocket(f"ws://127.0.0.1:{port}/session")
                break
            except (OSError, RuntimeError):
                if time.time() > end or browser.poll() is not None:
                    raise RuntimeError("Firefox did not start its WebDriver BiDi server")
                time.sleep(0.3)
        dt = BiDi(ws)
        version = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.strip()
        checks(dt, url, version, False)
    finally:
        browser.terminate()
        try:
            browser.wait(timeout=20)
        except subprocess.TimeoutExpired:
            browser.kill()


def main():
    page = os.path.join(WORK, "tuner.html")
    p = subprocess.run([EXE, "tuner", "--out", page], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    url = "file://" + page
    profile = os.path.join(WORK, "profile")
    browser = subprocess.Popen(
        [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", "--user-data-dir=" + profile, "--remote-debugging-port=0",
         "--window-size=1400,1000", "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        port_file = os.path.join(profile, "DevToolsActivePort")
        end = time.time() + 60
        while not (os.path.exists(port_file) and len(open(port_file).read().split()) >= 2):
            if time.time() > end or browser.poll() is not None:
                raise RuntimeError(f"Chromium did not start ({CHROMIUM})")
            time.sleep(0.1)
        port = open(port_file).read().split()[0]
        targets = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30))
        target = next(t for t in targets if t["type"] == "page")
        dt = DevTools(WebSocket(target["webSocketDebuggerUrl"]))
        dt.call("Page.enable")
        dt.call("Runtime.enable")
        dt.call("Emulation.setDeviceMetricsOverride", width=1400, height=1000,
                deviceScaleFactor=1, mobile=False)
        if "--hostile-only" not in sys.argv:
            checks(dt, url, "Chromium " + dt.call("Browser.getVersion")["product"], True)
        hostile(dt)
    finally:
        browser.terminate()
        try:
            browser.wait(timeout=20)
        except subprocess.TimeoutExpired:
            browser.kill()
    if "--hostile-only" not in sys.argv:
        firefox(url)
    if failures:
        sys.exit(f"tuner-test: {len(failures)} FAILED checks ({WORK})")
    print(f"tuner-test: ok ({WORK})")


main()
