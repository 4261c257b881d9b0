"""Headless Chromium over the DevTools protocol, for screenshots and page tests.

    with HeadlessChromium() as browser:            # Debian's `chromium`
        browser.load("file:///.../replay.html")    # offline by default
        browser.evaluate("viewer.animator.seek(1.0)")
        png = browser.screenshot()
        assert browser.errors == [] and browser.blocked == []

The browser is driven over `--remote-debugging-pipe` (the DevTools protocol as
NUL-separated JSON on file descriptors 3 and 4), so no port is opened and no
Python package beyond the standard library is needed. WebGL renders in
software (SwiftShader), so the Meshcat pages draw their scene with no GPU and
no display.

Network: `offline=True` (the default) puts the page in DevTools' offline mode
and makes every host name unresolvable, so only file:, data: and blob: URLs
load; `offline=False` allows localhost only (a live Meshcat server). Either
way `blocked` lists every other URL the page tried to load, and `errors` every
JavaScript exception, console.error/console.assert and browser log entry of
level "error".
"""

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome",
                  "google-chrome-stable")
LOCAL_SCHEMES = ("file:", "data:", "blob:", "about:", "chrome:", "devtools:")
LOCAL_HOSTS = ("http://localhost", "ws://localhost", "http://127.0.0.1",
               "ws://127.0.0.1")


class BrowserError(RuntimeError):
    """Chromium is missing, did not start, or a DevTools command failed."""


def find_chromium():
    """The path of a Chromium (or Chrome) executable on PATH, or None."""
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


class HeadlessChromium:
    """One headless Chromium with one page; a context manager.

    width, height: the page's viewport [px]. offline: see the module doc.
    timeout_s: how long a command or a page load may take.
    """

    def __init__(self, executable=None, *, width=1280, height=800,
                 offline=True, timeout_s=60.0):
        executable = executable or find_chromium()
        if executable is None:
            raise BrowserError("no Chromium on PATH (apt-get install chromium)")
        self.offline = offline
        self.timeout_s = float(timeout_s)
        self.errors = []
        self.blocked = []
        self.console = []
        self._next_id = 0
        self._buffer = b""
        self._events = []
        self._profile = tempfile.mkdtemp(prefix="drake_osc_chromium_")
        self._log = open(os.path.join(self._profile, "stderr.log"), "w+b")
        rules = "MAP * ~NOTFOUND" + ("" if offline else " , EXCLUDE localhost")
        args = [executable, "--headless", "--remote-debugging-pipe",
                "--no-sandbox", "--disable-dev-shm-usage", "--no-first-run",
                "--no-default-browser-check", "--disable-extensions",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--mute-audio", "--hide-scrollbars",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                f"--host-resolver-rules={rules}",
                f"--user-data-dir={self._profile}",
                f"--window-size={int(width)},{int(height)}", "about:blank"]
        # The shell moves our pipe ends to the descriptors 3 and 4 that
        # --remote-debugging-pipe reads and writes.
        self._process = subprocess.Popen(
            ["sh", "-c", 'exec "$0" "$@" 3<&0 4>&1 0</dev/null 1>&2', *args],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self._log)
        try:
            target = self._call("Target.getTargets")["targetInfos"]
            page = next(t for t in target if t["type"] == "page")
            self._session = self._call("Target.attachToTarget", {
                "targetId": page["targetId"], "flatten": True})["sessionId"]
            for domain in ("Page", "Runtime", "Log", "Network"):
                self.call(f"{domain}.enable")
            self.call("Emulation.setDeviceMetricsOverride", {
                "width": int(width), "height": int(height),
                "deviceScaleFactor": 1, "mobile": False})
            if offline:
                self.call("Network.emulateNetworkConditions", {
                    "offline": True, "latency": 0, "downloadThroughput": -1,
                    "uploadThroughput": -1})
        except BaseException:
            self.close()
            raise

    # -- the protocol -------------------------------------------------------

    def _read_message(self, deadline):
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise BrowserError("timed out waiting for Chromium"
                                   + self._stderr_tail())
            ready, _, _ = select.select([self._process.stdout], [], [],
                                        remaining)
            if not ready:
                continue
            chunk = os.read(self._process.stdout.fileno(), 1 << 20)
            if not chunk:
                raise BrowserError("Chromium exited" + self._stderr_tail())
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def _call(self, method, params=None, session=None):
        self._next_id += 1
        message = {"id": self._next_id, "method": method,
                   "params": params or {}}
        if session:
            message["sessionId"] = session
        self._process.stdin.write(json.dumps(message).encode() + b"\0")
        self._process.stdin.flush()
        deadline = time.monotonic() + self.timeout_s
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise BrowserError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self._event(reply)

    def call(self, method, params=None):
        """Sends a DevTools command to the page; returns its result."""
        return self._call(method, params, self._session)

    def _event(self, message):
        method, params = message.get("method"), message.get("params", {})
        if method is None:
            return
        self._events.append(method)
        if method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            text = details.get("exception", {}).get("description") \
                or details.get("text", "exception")
            self.errors.append(f"exception: {text}")
        elif method == "Runtime.consoleAPICalled":
            text = " ".join(str(a.get("value", a.get("description", "")))
                            for a in params.get("args", []))
            self.console.append(f"{params['type']}: {text}")
            if params["type"] in ("error", "assert"):
                self.errors.append(f"console.{params['type']}: {text}")
        elif method == "Log.entryAdded":
            entry = params["entry"]
            if entry.get("level") == "error":
                self.errors.append(f"log: {entry.get('text')} "
                                   f"{entry.get('url', '')}".strip())
        elif method == "Network.requestWillBeSent":
            url = params["request"]["url"]
            if not self._allowed(url):
                self.blocked.append(url)

    def _allowed(self, url):
        if url.startswith(LOCAL_SCHEMES):
            return True
        return not self.offline and url.startswith(LOCAL_HOSTS)

    def _wait_for_event(self, method):
        deadline = time.monotonic() + self.timeout_s
        while method not in self._events:
            self._event(self._read_message(deadline))

    def _stderr_tail(self):
        try:
            self._log.flush()
            self._log.seek(0)
            lines = self._log.read().decode(errors="replace").splitlines()
        except (OSError, ValueError):
            return ""
        return (": " + " | ".join(lines[-5:])) if lines else ""

    # -- what a test or a script does ----------------------------------------

    def load(self, url):
        """Navigates to `url` and waits for its load event."""
        self._events.clear()
        result = self.call("Page.navigate", {"url": url})
        if result.get("errorText"):
            raise BrowserError(f"{url}: {result['errorText']}")
        self._wait_for_event("Page.loadEventFired")

    def evaluate(self, expression):
        """The value of a JavaScript expression (promises are awaited)."""
        result = self.call("Runtime.evaluate", {
            "expression": expression, "awaitPromise": True,
            "returnByValue": True})
        if "exceptionDetails" in result:
            details = result["exceptionDetails"]
            raise BrowserError(
                f"{expression[:60]}: "
                f"{details.get('exception', {}).get('description', details)}")
        return result.get("result", {}).get("value")

    def wait_frames(self, count=3):
        """Waits for `count` animation frames (the page has drawn)."""
        self.evaluate("new Promise(done => { let n = %d; const step = () => "
                      "(--n > 0 ? requestAnimationFrame(step) : done(true)); "
                      "requestAnimationFrame(step); })" % int(count))

    def screenshot(self, path=None):
        """The page as PNG bytes (also written to `path` if given)."""
        data = base64.b64decode(self.call(
            "Page.captureScreenshot", {"format": "png"})["data"])
        if path is not None:
            os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
            with open(path, "wb") as f:
                f.write(data)
        return data

    def close(self):
        process = getattr(self, "_process", None)
        if process is not None and process.poll() is None:
            try:
                self._call("Browser.close")
            except (BrowserError, OSError, ValueError):
                pass
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if not self._log.closed:
            self._log.close()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def show_animation_time(browser, t):
    """Pauses a Meshcat page's animation (a replay) at time `t` [s] and waits
    until the page has drawn it."""
    browser.evaluate("viewer.animator.pause(); viewer.animator.seek(%r); "
                     "viewer.set_dirty(); true" % float(t))
    browser.wait_frames(3)


def count_meshes(browser):
    """The number of meshes in a Meshcat page's three.js scene."""
    return browser.evaluate("(() => { let n = 0; viewer.scene.traverse("
                            "o => { if (o.isMesh) n += 1; }); return n; })()")
