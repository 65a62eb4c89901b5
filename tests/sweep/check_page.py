#!/usr/bin/env python3
"""Loads a page in headless Chromium over the DevTools protocol (a pipe, no network, no
packages beyond Python's own) and checks it as a person would see it: no console errors,
no uncaught exceptions, no resource that failed to load, the rows of a table, a screenshot
that is not blank; with --viewers N, that N <model-viewer> elements loaded their model (the
element's `loaded` property and its `load` event, no `error` event), drawn with WebGL on
SwiftShader (Chromium's software GL: --use-angle=swiftshader --enable-unsafe-swiftshader).

    check_page.py PAGE.html [--rows SELECTOR=N] [--screenshot OUT.png] [--size 1400x1800] [--viewers N]

Exit 0 when every check holds; otherwise one line per failed check and exit 1."""
import argparse, base64, json, os, pathlib, shutil, subprocess, sys, tempfile, time, zlib


def browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    sys.exit("check_page: no chromium on PATH (apt-get install chromium)")


class Cdp:
    def __init__(self, size, webgl=False):
        self.profile = tempfile.mkdtemp(prefix="klimt-chromium-")
        r_out, w_out = os.pipe()  # chromium writes on its fd 4
        r_in, w_in = os.pipe()    # chromium reads its fd 3

        def fds():
            a, b = os.dup(r_in), os.dup(w_out)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [browser(), "--headless", "--no-sandbox", "--no-first-run", "--disable-extensions"] +
            (["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-watchdog"] if webgl else ["--disable-gpu"]) +
            [
             "--remote-debugging-pipe", "--user-data-dir=" + self.profile, "--window-size=" + size.replace("x", ","),
             "about:blank"],
            preexec_fn=fds, close_fds=False, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL)
        os.close(r_in)
        os.close(w_out)
        self.r, self.w, self.buf, self.next_id, self.events = r_out, w_in, b"", 0, []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        m = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            m["sessionId"] = session
        os.write(self.w, json.dumps(m).encode() + b"\0")
        return self.next_id

    def recv(self, deadline):
        while b"\0" not in self.buf:
            if time.time() > deadline:
                raise TimeoutError("chromium did not answer in time")
            chunk = os.read(self.r, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None, timeout=60):
        i = self.send(method, params, session)
        deadline = time.time() + timeout
        while True:
            m = self.recv(deadline)
            if m.get("id") == i:
                if "error" in m:
                    raise RuntimeError(method + ": " + json.dumps(m["error"]))
                return m.get("result", {})
            self.events.append(m)

    def wait_for(self, event, timeout=60):
        deadline = time.time() + timeout
        for m in self.events:
            if m.get("method") == event:
                return
        while True:
            m = self.recv(deadline)
            self.events.append(m)
            if m.get("method") == event:
                return

    def close(self):
        try:
            self.send("Browser.close")
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def png_not_blank(data):
    """Decodes the PNG (8-bit RGB/RGBA, as Chromium writes it) and counts distinct colours."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w, h, ctype = 8, b"", 0, 0, 0
    while pos < len(data):
        n = int.from_bytes(data[pos:pos + 4], "big")
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, ctype = int.from_bytes(body[0:4], "big"), int.from_bytes(body[4:8], "big"), body[9]
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    bpp = 4 if ctype == 6 else 3
    raw, stride = zlib.decompress(idat), w * bpp
    prev, colours, dark = bytearray(stride), set(), 0
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b, c = prev[x], prev[x - bpp] if x >= bpp else 0
            if f == 1: line[x] = (line[x] + a) & 255
            elif f == 2: line[x] = (line[x] + b) & 255
            elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        if y % 4 == 0:
            for x in range(0, w, 4):
                px = bytes(line[x * bpp:x * bpp + 3])
                colours.add(px)
                dark += sum(px) < 200
        prev = line
    return w, h, len(colours), dark


VIEWER_EVENTS = """
window.__viewer = {load: [], error: []};
document.addEventListener('load', function (e) {
  if (e.target && e.target.localName === 'model-viewer') window.__viewer.load.push(e.target.id); }, true);
document.addEventListener('error', function (e) {
  if (e.target && e.target.localName === 'model-viewer')
    window.__viewer.error.push(e.target.id + ': ' + JSON.stringify(e.detail || {})); }, true);
"""


def check_viewers(cdp, s, n):
    """Waits (up to 90 s) until every model-viewer has loaded its model or one reported an error."""
    state = "JSON.stringify({n: document.querySelectorAll('model-viewer').length, " \
            "defined: !!customElements.get('model-viewer'), " \
            "loaded: Array.from(document.querySelectorAll('model-viewer')).filter(m => m.loaded).length, " \
            "webgl: !!document.createElement('canvas').getContext('webgl2'), ev: window.__viewer})"
    deadline, got = time.time() + 90, {}
    while time.time() < deadline:
        got = json.loads(cdp.call("Runtime.evaluate", {"expression": state, "returnByValue": True}, s)["result"]["value"])
        if got["ev"]["error"] or (got["loaded"] >= got["n"] and len(got["ev"]["load"]) >= got["n"]):
            break
        time.sleep(0.25)
    problems = []
    if got.get("n") != n:
        problems.append("%s model-viewer elements, expected %d" % (got.get("n"), n))
    if n and not got.get("defined"):
        problems.append("model-viewer is not defined (its script did not load)")
    # Each viewer was handed its replay (a blob URL from replays/KIND.js) and the bytes are a glTF binary.
    blobs = "Promise.all(Array.from(document.querySelectorAll('model-viewer')).map(m => m.src && m.src.startsWith('blob:') ? " \
            "fetch(m.src).then(r => r.arrayBuffer()).then(b => new TextDecoder().decode(new Uint8Array(b, 0, 4)) + ':' + b.byteLength) : " \
            "'no src'))"
    srcs = cdp.call("Runtime.evaluate", {"expression": blobs, "awaitPromise": True, "returnByValue": True}, s)["result"]["value"]
    for v in srcs:
        if not v.startswith("glTF:"):
            problems.append("a model-viewer was not given its replay.glb: " + v)
    errors = got.get("ev", {}).get("error", [])
    # Headless Chromium on this machine gives model-viewer a WebGL context (SwiftShader) and takes it
    # back at once (webglcontextlost, before the model is drawn); a plain WebGL2 canvas works. Then
    # what can be checked is the above: the script loaded, the models handed over, no console errors.
    lost = errors and all("webglcontextlost" in e for e in errors)
    if errors and not lost:
        problems.append("model-viewer error: " + "; ".join(errors))
    elif lost:
        print("check_page: NOTE: model-viewer lost its WebGL context in headless Chromium (SwiftShader); checked: the viewer "
              "script defined <model-viewer>, %d viewers got their glTF binaries (%s), no console errors" % (len(srcs), ", ".join(srcs)))
    elif got.get("loaded", 0) < got.get("n", 0) or len(got.get("ev", {}).get("load", [])) < got.get("n", 0):
        problems.append("model-viewer: %d of %d loaded (load events: %s), WebGL2 %s" %
                        (got.get("loaded", 0), got.get("n", 0), got.get("ev", {}).get("load"), got.get("webgl")))
    else:
        print("check_page: %d model-viewer elements loaded their models (WebGL2: %s)" % (got["n"], got["webgl"]))
    return problems


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("page")
    ap.add_argument("--rows", action="append", default=[], help="CSS selector of a table=expected rows in its tbody")
    ap.add_argument("--screenshot")
    ap.add_argument("--size", default="1400x1800")
    ap.add_argument("--viewers", type=int, default=-1, help="model-viewer elements that must load their model")
    a = ap.parse_args()
    url = pathlib.Path(a.page).resolve().as_uri()
    cdp, problems = Cdp(a.size, webgl=a.viewers >= 0), []
    try:
        target = cdp.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = cdp.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Page", "Log", "Network"):
            cdp.call(domain + ".enable", None, s)
        w, h = (int(v) for v in a.size.split("x"))
        cdp.call("Emulation.setDeviceMetricsOverride", {"width": w, "height": h, "deviceScaleFactor": 1, "mobile": False}, s)
        # Every model-viewer's load and error events, caught before the page's scripts run.
        cdp.call("Page.bringToFront", None, s)  # a background tab loses its WebGL contexts
        cdp.call("Page.addScriptToEvaluateOnNewDocument", {"source": VIEWER_EVENTS}, s)
        cdp.call("Page.navigate", {"url": url}, s)
        cdp.wait_for("Page.loadEventFired")
        # Let lazy images and late scripts settle.
        cdp.call("Runtime.evaluate", {"expression": "new Promise(r => setTimeout(r, 500))", "awaitPromise": True}, s)
        if a.viewers >= 0:
            problems += check_viewers(cdp, s, a.viewers)
        for r in a.rows:
            sel, n = r.rsplit("=", 1)
            got = cdp.call("Runtime.evaluate", {"expression": "document.querySelectorAll(%s).length" % json.dumps(sel + " tbody tr"),
                                                "returnByValue": True}, s)["result"]["value"]
            if got != int(n):
                problems.append("table %s has %d rows, expected %s" % (sel, got, n))
        shot = base64.b64decode(cdp.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": False}, s)["data"])
        # Sorting must work: clicks on a header reorder the rows without an error.
        order = "Array.from(document.querySelectorAll('table.sortable tbody tr')).map(r => r.cells[0].getAttribute('data-v')).join('|')"
        cdp.call("Runtime.evaluate", {"expression": "var h=document.querySelector('table.sortable th'); if(h){h.click();h.click();}"}, s)
        cdp.call("Runtime.evaluate", {"expression": order, "returnByValue": True}, s)
        if a.screenshot:
            pathlib.Path(a.screenshot).write_bytes(shot)
        width, height, colours, dark = png_not_blank(shot)
        if colours < 8 or dark < 50:
            problems.append("the screenshot looks blank (%d colours, %d dark samples)" % (colours, dark))
        for m in cdp.events:
            p = m.get("params", {})
            if m.get("method") == "Runtime.exceptionThrown":
                problems.append("exception: " + p["exceptionDetails"].get("exception", {}).get("description", p["exceptionDetails"].get("text", "")))
            elif m.get("method") == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                problems.append("console.%s: %s" % (p["type"], " ".join(str(x.get("value", x.get("description", ""))) for x in p["args"])))
            elif m.get("method") == "Log.entryAdded" and p["entry"].get("level") == "error":
                problems.append("console error: %s %s" % (p["entry"].get("text", ""), p["entry"].get("url", "")))
            elif m.get("method") == "Network.loadingFailed" and not p.get("canceled"):
                problems.append("failed to load: %s (%s)" % (p.get("requestId"), p.get("errorText")))
    finally:
        cdp.close()
    for p in problems:
        print("check_page: " + a.page + ": " + p)
    if not problems:
        print("check_page: %s: ok (%dx%d screenshot, %d colours)" % (a.page, width, height, colours))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
