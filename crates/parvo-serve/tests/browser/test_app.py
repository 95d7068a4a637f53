#!/usr/bin/env python3
"""The explorer in a real browser: Chromium (Debian's) driven by Selenium.

Starts `parvo serve --port 0`, loads the page, changes the filter and checks
that the image changed, clicks a pixel and checks that the inspector drew a
footprint, turns on the split view and waits for PSNR/SSIM, and fails on
any console error. Screenshots go to --out.

Run it without network (Chromium reaches for it by itself):
    unshare -n sh -c 'ip link set lo up; python3 test_app.py --parvo target/release/parvo --out out/'
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import WebDriverWait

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


def image_hash(driver):
    """A checksum of the shown image's pixels (and whether it is the full frame)."""
    return driver.execute_script(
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


def choose(driver, select_id, value):
    """Picks an option by keyboard, as a user without a mouse would (typing
    its name on the focused select; no popup is opened)."""
    el = driver.find_element(By.ID, select_id)
    time.sleep(1.2)  # past the type-ahead buffer of the previous choice
    el.send_keys(value)
    got = el.get_attribute("value")
    if got != value:
        raise AssertionError(f"#{select_id}: typing {value!r} selected {got!r}")


def wait_image(driver, not_equal=None):
    def ready(d):
        h = image_hash(d)
        return h if h and h != not_equal else False

    return WebDriverWait(driver, TIMEOUT).until(ready)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parvo", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--chromedriver", default="/usr/bin/chromedriver")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    root = tempfile.mkdtemp(prefix="parvo-browser-")
    server, url = start_server(args.parvo, root)
    opts = webdriver.ChromeOptions()
    opts.binary_location = args.chromium
    for a in ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              "--window-size=1400,1000", "--no-first-run", "--disable-extensions",
              "--disable-background-networking", "--disable-component-update"]:
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(args.chromedriver), options=opts)
    driver.set_page_load_timeout(TIMEOUT)
    driver.set_script_timeout(TIMEOUT)
    failures = []
    try:
        driver.get(url + "?scene=builtin:bench/plane_grazing")
        first = wait_image(driver)
        print("first frame", first)

        # Change the filter: the image changes.
        choose(driver, "filter", "nearest")
        second = wait_image(driver, not_equal=first)
        print("after filter=nearest", second)
        choose(driver, "filter", "fpa")
        wait_image(driver, not_equal=second)
        driver.save_screenshot(os.path.join(args.out, "app.png"))

        # Click a pixel on the plane: the inspector draws its footprint.
        img = driver.find_element(By.ID, "img_a")
        w, h = img.size["width"], img.size["height"]
        # (Offsets from the element's centre.)
        ActionChains(driver).move_to_element_with_offset(img, int(w * 0.05), int(h * 0.1)).click().perform()
        WebDriverWait(driver, TIMEOUT).until(
            lambda d: d.find_element(By.ID, "footprint").get_attribute("data-drawn") == "1"
        )
        table = driver.find_element(By.ID, "inspect_table").text
        print(table)
        for word in ["anisotropy", "level of detail", "probes", "du/dx"]:
            if word not in table:
                failures.append(f"the inspector does not show {word!r}")
        driver.save_screenshot(os.path.join(args.out, "inspector.png"))
        driver.find_element(By.ID, "side").screenshot(os.path.join(args.out, "inspector_panel.png"))

        # Split view: trilinear | area, PSNR and SSIM between them.
        choose(driver, "filter", "trilinear")
        driver.find_element(By.ID, "split").click()
        WebDriverWait(driver, TIMEOUT).until(
            lambda d: "PSNR" in d.find_element(By.ID, "metrics").text
        )
        # The divider moves by keyboard.
        div = driver.find_element(By.ID, "divider")
        div.send_keys("\ue012" * 5)  # ArrowLeft
        if div.get_attribute("aria-valuenow") != "40":
            failures.append(f"divider at {div.get_attribute('aria-valuenow')} after 5 x ArrowLeft")
        print(driver.find_element(By.ID, "metrics").text)
        driver.save_screenshot(os.path.join(args.out, "split.png"))

        # The mip pyramid: every level loaded.
        n = driver.execute_script(
            "return [...document.querySelectorAll('#pyramid img')].filter(i => i.complete && i.naturalWidth > 0).length"
        )
        if n < 11:
            WebDriverWait(driver, TIMEOUT).until(lambda d: d.execute_script(
                "return [...document.querySelectorAll('#pyramid img')].every(i => i.complete && i.naturalWidth > 0)"))

        # At laptop width nothing overflows sideways.
        driver.set_window_size(1280, 800)
        time.sleep(0.5)
        overflow = driver.execute_script("return document.documentElement.scrollWidth > window.innerWidth")
        if overflow:
            failures.append("the page scrolls sideways at 1280 px")
        driver.save_screenshot(os.path.join(args.out, "laptop.png"))

        logs = driver.get_log("browser")
        for entry in logs:
            print("console:", entry)
        errors = [e for e in logs if e["level"] in ("SEVERE", "ERROR")]
        if errors:
            failures.append(f"{len(errors)} console error(s): {errors}")
    except Exception:
        driver.save_screenshot(os.path.join(args.out, "failure.png"))
        print("status:", driver.find_element(By.ID, "status").text)
        print("inspector:", driver.find_element(By.ID, "inspect_table").text)
        for entry in driver.get_log("browser"):
            print("console:", entry)
        raise
    finally:
        driver.quit()
        server.terminate()
        try:
            server.wait(10)
        except subprocess.TimeoutExpired:
            server.kill()
    if failures:
        for f in failures:
            print("FAIL:", f)
        sys.exit(1)
    print("browser test passed; screenshots in", args.out)


if __name__ == "__main__":
    main()
