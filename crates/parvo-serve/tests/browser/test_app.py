#!/usr/bin/env python3
"""The explorer in real browsers: Chromium (Debian's, driven by Selenium
through chromedriver) and Firefox ESR (Debian's, driven by Marionette, its
own remote protocol: Debian ships no geckodriver, and Selenium would
download one).

Starts `parvo serve --port 0`, loads the page, changes the filter by
keyboard and checks that the image changed, clicks a pixel and checks that
the inspector drew a footprint, turns on the split view and waits for
PSNR/SSIM, moves the divider by keyboard and by dragging it with the mouse,
checks the pyramid loaded and that nothing scrolls sideways at 1280 px, and
fails on any console error. Screenshots go to --out/BROWSER/.

Run it without network (both browsers reach for it by themselves):
    unshare -n sh -c 'ip link set lo up; python3 test_app.py --browser chromium --parvo target/release/parvo --out out/'
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

TIMEOUT = 90  # seconds for any one wait


def start_server(parvo, root):
    proc = subprocess.Popen(
        [parvo, "serve", "--port", "0", "--root", root],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 30
    line = ""
    while time.time() < deadline:
        line = proc.stdout.readline().strip()
        if line.startswith("http://127.0.0.1:"):
            return proc, line
        if proc.poll() is not None:
            break
    proc.kill()
    raise SystemExit(f"parvo serve did not print its URL: {line!r} {proc.stderr.read()}")


def wait_for(what, fn, timeout=TIMEOUT):
    """Polls `fn` until it returns something truthy (bounded)."""
    deadline = time.time() + timeout
    while True:
        got = fn()
        if got:
            return got
        if time.time() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.1)


# ---------------------------------------------------------------- drivers
# The few things the test does, over each browser's own driver. Pointer
# offsets are from the element's centre in both (the WebDriver rule).


class Browser:
    """What both drivers' elements do alike (Selenium's and Marionette's
    elements share text, send_keys, click, get_attribute, get_property)."""

    def text(self, id_):
        return self.el(id_).text

    def attr(self, id_, name):
        # The attribute, else the property (a select's value).
        e = self.el(id_)
        got = e.get_attribute(name)
        return got if got is not None else e.get_property(name)

    def keys(self, id_, keys):
        self.el(id_).send_keys(keys)

    def click(self, id_):
        self.el(id_).click()


class Chromium(Browser):
    name = "chromium"

    def __init__(self, binary, chromedriver):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        opts = webdriver.ChromeOptions()
        opts.binary_location = binary
        for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                  "--window-size=1400,1000", "--no-first-run", "--disable-extensions",
                  "--disable-background-networking", "--disable-component-update"]:
            opts.add_argument(a)
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        self.d = webdriver.Chrome(service=Service(chromedriver), options=opts)
        self.d.set_page_load_timeout(TIMEOUT)
        self.d.set_script_timeout(TIMEOUT)

    def get(self, url):
        self.d.get(url)

    def js(self, script, *args):
        return self.d.execute_script(script, *args)

    def el(self, id_):
        from selenium.webdriver.common.by import By

        return self.d.find_element(By.ID, id_)

    def click_at(self, id_, dx, dy):
        from selenium.webdriver.common.action_chains import ActionChains

        ActionChains(self.d).move_to_element_with_offset(self.el(id_), dx, dy).click().perform()

    def drag(self, id_, dx):
        from selenium.webdriver.common.action_chains import ActionChains

        ActionChains(self.d).click_and_hold(self.el(id_)).move_by_offset(dx, 0).release().perform()

    def size(self, id_):
        s = self.el(id_).size
        return s["width"], s["height"]

    def window(self, w, h):
        self.d.set_window_size(w, h)

    def shot(self, path, id_=None):
        if id_:
            self.el(id_).screenshot(path)
        else:
            self.d.save_screenshot(path)

    def console(self):
        """[(level, message)] of the page's console so far."""
        return [(e["level"], e["message"]) for e in self.d.get_log("browser")]

    def errors(self, entries):
        return [e for e in entries if e[0] in ("SEVERE", "ERROR")]

    def quit(self):
        self.d.quit()


class Firefox(Browser):
    name = "firefox"

    def __init__(self, binary):
        from marionette_driver.marionette import Marionette

        self.profile = tempfile.mkdtemp(prefix="parvo-firefox-")
        with open(os.path.join(self.profile, "user.js"), "w") as f:
            for pref in ['"marionette.port", 0', '"browser.shell.checkDefaultBrowser", false',
                         '"datareporting.policy.dataSubmissionEnabled", false',
                         '"app.update.disabledForTesting", true',
                         '"browser.aboutwelcome.enabled", false']:
                f.write(f"user_pref({pref});\n")
        self.proc = subprocess.Popen(
            [binary, "--headless", "--marionette", "--remote-allow-system-access", "--no-remote",
             "--profile", self.profile,
             "--width", "1400", "--height", "1000", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        # Port 0: Firefox picks a free port and writes it into the profile.
        port_file = os.path.join(self.profile, "MarionetteActivePort")
        port = int(wait_for("Firefox's Marionette port", lambda: os.path.exists(port_file)
                            and open(port_file).read().strip(), 60))
        self.m = Marionette(host="127.0.0.1", port=port)
        self.m.start_session(timeout=60)
        self.m.timeout.page_load = TIMEOUT
        self.m.timeout.script = TIMEOUT

    def get(self, url):
        self.m.navigate(url)

    def js(self, script, *args):
        # Marionette runs the body as a function too, with `arguments`.
        return self.m.execute_script(script, script_args=list(args))

    def el(self, id_):
        from marionette_driver.by import By

        return self.m.find_element(By.ID, id_)

    def _pointer(self):
        return self.m.actions.sequence("pointer", "mouse", {"pointerType": "mouse"})

    def click_at(self, id_, dx, dy):
        self._pointer().pointer_move(dx, dy, origin=self.el(id_)).pointer_down().pointer_up().perform()
        self.m.actions.release()

    def drag(self, id_, dx):
        (self._pointer().pointer_move(0, 0, origin=self.el(id_)).pointer_down()
         .pointer_move(dx // 2, 0, origin="pointer").pointer_move(dx - dx // 2, 0, origin="pointer")
         .pointer_up().perform())
        self.m.actions.release()

    def size(self, id_):
        r = self.el(id_).rect
        return r["width"], r["height"]

    def window(self, w, h):
        self.m.set_window_rect(width=w, height=h)

    def shot(self, path, id_=None):
        png = self.m.screenshot(element=self.el(id_) if id_ else None, format="binary")
        with open(path, "wb") as f:
            f.write(png)

    def console(self):
        """[(level, message)] of the console: every message and script error
        the browser logged (read from its console service in the chrome
        context), less Firefox's own chrome messages."""
        with self.m.using_context("chrome"):
            entries = self.m.execute_script("""
                return Services.console.getMessageArray().map(m => {
                  if (m instanceof Ci.nsIScriptError) {
                    return [(m.flags & Ci.nsIScriptError.warningFlag) ? 'WARNING' : 'ERROR',
                            m.sourceName + ':' + m.lineNumber + ' ' + m.errorMessage, m.sourceName];
                  }
                  return ['INFO', m.message, ''];
                });
            """)
        return [(lvl, msg) for lvl, msg, src in entries if src.startswith("http")]

    def errors(self, entries):
        return [e for e in entries if e[0] == "ERROR"]

    def quit(self):
        try:
            self.m.delete_session()
        finally:
            self.proc.terminate()
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()


# ---------------------------------------------------------------- the test


def image_hash(b):
    """A checksum of the shown image's pixels (and whether it is the full frame)."""
    return b.js(
        """
        const img = document.getElementById('img_a');
        if (!img.complete || !img.naturalWidth || img.dataset.full !== '1') return null;
        const c = document.createElement('canvas');
        c.width = img.naturalWidth; c.height = img.naturalHeight;
        const g = c.getContext('2d');
        g.drawImage(img, 0, 0);
        const d = g.getImageData(0, 0, c.width, c.height).data;
        let h = 0;
        for (let i = 0; i < d.length; i++) h = (h * 31 + d[i]) >>> 0;
        return c.width + 'x' + c.height + ':' + h;
        """
    )


def choose(b, select_id, value):
    """Picks an option by keyboard, as a user without a mouse would (typing
    its name on the focused select; no popup is opened)."""
    time.sleep(1.2)  # past the type-ahead buffer of the previous choice
    b.keys(select_id, value)
    got = b.attr(select_id, "value")
    if got != value:
        raise AssertionError(f"#{select_id}: typing {value!r} selected {got!r}")


def wait_image(b, not_equal=None):
    return wait_for("the full frame", lambda: (lambda h: h if h and h != not_equal else None)(image_hash(b)))


def run(b, url, out):
    failures = []
    b.get(url + "?scene=builtin:bench/plane_grazing")
    first = wait_image(b)
    print("first frame", first)

    # Change the filter: the image changes.
    choose(b, "filter", "nearest")
    second = wait_image(b, not_equal=first)
    print("after filter=nearest", second)
    choose(b, "filter", "fpa")
    wait_image(b, not_equal=second)
    b.shot(os.path.join(out, "app.png"))

    # Click a pixel on the plane: the inspector draws its footprint.
    w, h = b.size("img_a")
    b.click_at("img_a", int(w * 0.05), int(h * 0.1))
    wait_for("the footprint", lambda: b.attr("footprint", "data-drawn") == "1")
    table = b.text("inspect_table")
    print(table)
    for word in ["anisotropy", "level of detail", "probes", "du/dx"]:
        if word not in table:
            failures.append(f"the inspector does not show {word!r}")
    b.shot(os.path.join(out, "inspector.png"))
    b.shot(os.path.join(out, "inspector_panel.png"), "side")

    # Split view: trilinear | area, PSNR and SSIM between them.
    choose(b, "filter", "trilinear")
    b.click("split")
    wait_for("PSNR", lambda: "PSNR" in b.text("metrics"))
    # The divider moves by keyboard...
    b.keys("divider", "\ue012" * 5)  # ArrowLeft
    if b.attr("divider", "aria-valuenow") != "40":
        failures.append(f"divider at {b.attr('divider', 'aria-valuenow')} after 5 x ArrowLeft")
    # ... and by dragging it: a quarter of the view to the right (40 % + 25 %).
    vw, _ = b.size("view")
    b.drag("divider", vw // 4)
    got = int(b.attr("divider", "aria-valuenow"))
    if abs(got - 65) > 2:
        failures.append(f"divider at {got} after dragging it a quarter of the view right from 40")
    print(b.text("metrics"))
    b.shot(os.path.join(out, "split.png"))

    # The mip pyramid: every level loaded.
    wait_for("the pyramid's levels", lambda: b.js(
        "const l = [...document.querySelectorAll('#pyramid img')];"
        "return l.length >= 11 && l.every(i => i.complete && i.naturalWidth > 0)"))

    # At laptop width nothing overflows sideways.
    b.window(1280, 800)
    time.sleep(0.5)
    if b.js("return document.documentElement.scrollWidth > window.innerWidth"):
        failures.append("the page scrolls sideways at 1280 px")
    b.shot(os.path.join(out, "laptop.png"))

    logs = b.console()
    for entry in logs:
        print("console:", entry)
    errors = b.errors(logs)
    if errors:
        failures.append(f"{len(errors)} console error(s): {errors}")
    return failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parvo", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--browser", choices=["chromium", "firefox"], default="chromium")
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--chromedriver", default="/usr/bin/chromedriver")
    ap.add_argument("--firefox", default="/usr/bin/firefox-esr")
    args = ap.parse_args()
    out = os.path.join(args.out, args.browser)
    os.makedirs(out, exist_ok=True)
    root = tempfile.mkdtemp(prefix="parvo-browser-")
    server, url = start_server(args.parvo, root)
    b = None
    try:
        b = Chromium(args.chromium, args.chromedriver) if args.browser == "chromium" else Firefox(args.firefox)
        try:
            failures = run(b, url, out)
        except Exception:
            b.shot(os.path.join(out, "failure.png"))
            print("status:", b.text("status"))
            print("inspector:", b.text("inspect_table"))
            for entry in b.console():
                print("console:", entry)
            raise
    finally:
        if b is not None:
            b.quit()
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
    if failures:
        for f in failures:
            print("FAIL:", f)
        sys.exit(1)
    print(f"{args.browser}: browser test passed; screenshots in {out}")


if __name__ == "__main__":
    main()
