"""The service and a headless Debian chromium, for the page tests and the
preview benchmark. The driver is selenium against the system chromium and
chromedriver (`make setup` installs both); nothing is downloaded."""

import os
import socket
import subprocess
import time
import urllib.request
from pathlib import Path

from selenium import webdriver
from selenium.webdriver.chrome.service import Service

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target/release/prot2prot"
CHROMIUM = os.environ.get("PROT2PROT_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("PROT2PROT_CHROMEDRIVER", "/usr/bin/chromedriver")
EXAMPLE = ROOT / "../shared/structures/examples/5iy4.pdb"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Service_:
    """`prot2prot serve` (the bundled models unless `models`) on a free loopback port."""

    def __init__(self, *extra: str, models: Path = ROOT / "models"):
        self.port = free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.log = open(ROOT / "target/web-service.log", "w")
        self.proc = subprocess.Popen(
            [str(BIN), "serve", "--bind", f"127.0.0.1:{self.port}", "--models", str(models), *extra],
            cwd=ROOT, stdout=self.log, stderr=subprocess.STDOUT,
        )
        deadline = time.time() + 120
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"service exited with {self.proc.returncode}; see target/web-service.log")
            try:
                with urllib.request.urlopen(f"{self.base}/readyz", timeout=2) as r:
                    if r.status == 200:
                        return
            except OSError:
                pass
            time.sleep(0.2)
        self.stop()
        raise RuntimeError("service not ready within 120 s; see target/web-service.log")

    def stop(self):
        self.proc.terminate()
        try:
            self.proc.wait(10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.log.close()


def browser(width: int = 1280, height: int = 900) -> webdriver.Chrome:
    o = webdriver.ChromeOptions()
    o.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
              f"--window-size={width},{height}", "--disable-gpu"):
        o.add_argument(a)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=o)


def body_attr(driver, name: str):
    return driver.execute_script("return document.body.dataset[arguments[0]] || null", name)


def wait_for(predicate, timeout: float = 60, what: str = "condition"):
    t = time.time()
    while time.time() - t < timeout:
        v = predicate()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def wait_rendered(driver, after: int = 0, timeout: float = 60):
    """Waits until the page has finished more than `after` renders."""
    def done():
        n = int(body_attr(driver, "renders") or 0)
        return n > after and body_attr(driver, "state") == "rendered"
    wait_for(done, timeout, f"render {after + 1}")
    return int(body_attr(driver, "renders"))


def url_bytes(driver, url: str) -> bytes:
    """The bytes behind a URL the page holds (blob: URLs live in the page)."""
    import base64
    b64 = driver.execute_async_script(
        """const done = arguments[arguments.length - 1];
        fetch(arguments[0]).then(r => r.arrayBuffer()).then(b => {
          let s = ''; const u = new Uint8Array(b);
          for (let i = 0; i < u.length; i += 0x8000) s += String.fromCharCode(...u.subarray(i, i + 0x8000));
          done(btoa(s));
        }).catch(e => done('ERR ' + e));""",
        url,
    )
    assert not b64.startswith("ERR"), b64
    return base64.b64decode(b64)


def shown_image(driver) -> bytes:
    """The bytes of the image the page shows."""
    return url_bytes(driver, driver.execute_script("return document.getElementById('image').src"))


def console_errors(driver):
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
