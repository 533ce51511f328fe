"""The web page in a real browser (headless Debian chromium): upload 5IY4,
drag to rotate, wait for the render, and check that the image the page shows
is the PNG the API returns for the viewport the page reports; a bad file
shows the service's problem detail; keyboard and 375 px use; no console
errors. Screenshots go to target/web/ (PROT2PROT_SCREENSHOTS=docs/images
writes the README's)."""

import io
import json
import os
import urllib.request
import uuid
from pathlib import Path

import pytest
from PIL import Image
from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.common.keys import Keys

from harness import (EXAMPLE, ROOT, Service_, body_attr, browser, console_errors, shown_image, url_bytes,
                     wait_for, wait_rendered)

SHOTS = Path(os.environ.get("PROT2PROT_SCREENSHOTS", ROOT / "target/web"))


@pytest.fixture(scope="module")
def service():
    # No PNG cache: the API's answer below is a fresh render, not the page's bytes.
    s = Service_("--cache-bytes", "0")
    yield s
    s.stop()


@pytest.fixture
def page(service):
    d = browser()
    d.get(service.base + "/")
    wait_for(lambda: d.find_element(By.ID, "style").get_attribute("value"), 20, "styles")
    yield d
    errors = console_errors(d)
    d.quit()
    assert not errors, f"console errors: {errors}"


def multipart(fields: dict, file_field: str, path: Path) -> tuple[bytes, str]:
    boundary = uuid.uuid4().hex
    out = io.BytesIO()
    for name, value in fields.items():
        out.write(f'--{boundary}\r\nContent-Disposition: form-data; name="{name}"\r\n'
                  f"Content-Type: application/json\r\n\r\n{value}\r\n".encode())
    out.write(f'--{boundary}\r\nContent-Disposition: form-data; name="{file_field}"; '
              f'filename="{path.name}"\r\nContent-Type: application/octet-stream\r\n\r\n'.encode())
    out.write(path.read_bytes())
    out.write(f"\r\n--{boundary}--\r\n".encode())
    return out.getvalue(), f"multipart/form-data; boundary={boundary}"


def api_render(service, path: Path, options: dict):
    body, ctype = multipart({"options": json.dumps(options)}, "structure", path)
    req = urllib.request.Request(service.base + "/v1/render", data=body, headers={"Content-Type": ctype})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.read(), dict(r.headers)
    except urllib.error.HTTPError as e:
        return e.code, e.read(), dict(e.headers)


def pixels(png: bytes):
    return Image.open(io.BytesIO(png)).convert("RGB").tobytes()


def test_upload_drag_render_matches_api(service, page):
    d = page
    d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
    n = wait_rendered(d)
    first_viewport = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    assert first_viewport["rotation"] == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    assert "atoms" in d.find_element(By.ID, "status").text or "Render time" in d.find_element(By.ID, "status").text

    canvas = d.find_element(By.ID, "canvas")
    ActionChains(d).click_and_hold(canvas).move_by_offset(30, 5).move_by_offset(40, 15).move_by_offset(20, 10).perform()
    # While dragging the preview is shown, not the stale render.
    assert not d.find_element(By.ID, "image").is_displayed()
    SHOTS.mkdir(parents=True, exist_ok=True)
    ActionChains(d).release().perform()
    n = wait_rendered(d, n)

    reported = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    assert reported["rotation"] != first_viewport["rotation"], "the drag did not rotate"
    shown = shown_image(d)
    style = d.find_element(By.ID, "style").get_attribute("value")
    size = int(d.find_element(By.ID, "size").get_attribute("value"))
    assert size == 512  # the default
    status, png, headers = api_render(service, EXAMPLE, {"style": style, "size": size, "viewport": reported})
    assert status == 200, png
    assert headers.get("x-cache", headers.get("X-Cache")) == "miss"
    assert Image.open(io.BytesIO(shown)).size == (512, 512)
    assert pixels(shown) == pixels(png), "the page shows a different image than the API renders for its viewport"

    # The permalink carries the view; the save link a meaningful name.
    assert "viewport=" in d.current_url and f"style={style}" in d.current_url
    assert d.find_element(By.ID, "save").get_attribute("download") == f"5iy4-{style}-512.png"
    d.save_screenshot(str(SHOTS / "page-desktop.png"))


def test_keyboard_rotates_zooms_and_renders(service, page):
    d = page
    d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
    n = wait_rendered(d)
    before = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    canvas = d.find_element(By.ID, "canvas")
    canvas.send_keys(Keys.ARROW_RIGHT, Keys.ARROW_RIGHT, "+", Keys.ENTER)
    n = wait_rendered(d, n)
    after = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    assert after["rotation"] != before["rotation"]
    assert after["dist"] < before["dist"]
    # Fit from the keyboard brings the distance back to the fitted one.
    canvas.send_keys("f")
    wait_rendered(d, n)
    fitted = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    assert fitted["rotation"] == after["rotation"] and fitted["dist"] != after["dist"]


def test_bad_file_shows_the_problem_detail(service, page, tmp_path):
    d = page
    bad = tmp_path / "notes.pdb"
    bad.write_text("these are my notes, not a structure\n")
    status, body, _ = api_render(service, bad, {})
    assert status == 400
    detail = json.loads(body)["detail"]
    d.find_element(By.ID, "file").send_keys(str(bad))
    err = d.find_element(By.ID, "error")
    wait_for(lambda: err.is_displayed() and err.text, 20, "the error message")
    assert detail in err.text
    assert body_attr(d, "state") == "error"
    # The browser logs the failed request itself as a console error; that one is expected.
    d.get_log("browser")


def test_usable_at_375_px(service):
    d = browser(375, 800)
    try:
        d.execute_cdp_cmd("Emulation.setDeviceMetricsOverride",
                          {"width": 375, "height": 800, "deviceScaleFactor": 1, "mobile": True})
        d.get(service.base + "/")
        wait_for(lambda: d.find_element(By.ID, "style").get_attribute("value"), 20, "styles")
        d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
        wait_rendered(d)
        width = d.execute_script("return document.documentElement.clientWidth")
        scroll = d.execute_script("return document.documentElement.scrollWidth")
        assert width == 375 and scroll <= width, f"page is {scroll} px wide at {width} px"
        stage = d.find_element(By.ID, "stage").rect
        assert stage["width"] >= 300, stage
        SHOTS.mkdir(parents=True, exist_ok=True)
        d.save_screenshot(str(SHOTS / "page-narrow.png"))
        assert not console_errors(d)
    finally:
        d.quit()


def test_animation_job_from_the_page(service, page):
    d = page
    d.find_element(By.ID, "size").send_keys("256")
    d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
    wait_rendered(d)
    frames = d.find_element(By.ID, "anim-frames")
    frames.clear()
    frames.send_keys("4")
    d.find_element(By.ID, "animate").click()
    save = d.find_element(By.ID, "anim-save")
    wait_for(lambda: save.is_displayed() or d.find_element(By.ID, "error").text, 120, "the animation")
    assert save.is_displayed(), d.find_element(By.ID, "error").text
    style = d.find_element(By.ID, "style").get_attribute("value")
    assert save.get_attribute("download") == f"5iy4-{style}-turntable.gif"
    gif = url_bytes(d, save.get_attribute("href"))
    assert gif[:6] in (b"GIF89a", b"GIF87a")
    im = Image.open(io.BytesIO(gif))
    assert im.size == (256, 256) and im.n_frames == 4


def test_chain_boxes_filter_the_render(service, page):
    d = page
    d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
    n = wait_rendered(d)
    boxes = d.find_elements(By.CSS_SELECTOR, "#chains input")
    chains = [b.get_attribute("value") for b in boxes]
    assert chains == ["A", "B", "C", "D", "E", "F"], chains
    boxes[0].click()
    n = wait_rendered(d, n)
    assert "chains=B%2CC%2CD%2CE%2CF" in d.current_url
    reported = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    style = d.find_element(By.ID, "style").get_attribute("value")
    status, png, _ = api_render(service, EXAMPLE, {"style": style, "viewport": reported, "chains": chains[1:]})
    assert status == 200
    assert pixels(shown_image(d)) == pixels(png)


def test_with_api_keys_the_page_asks_for_one_and_then_works(tmp_path):
    keys = tmp_path / "keys"
    keys.write_text("# test key\nweb-test-key-0123456789\n")
    service = Service_("--api-keys-file", str(keys))
    d = browser()
    try:
        d.get(service.base + "/")
        access = d.find_element(By.ID, "access-set")
        wait_for(access.is_displayed, 20, "the API key box")
        assert "API key required" in d.find_element(By.ID, "error").text
        d.find_element(By.ID, "api-key").send_keys("web-test-key-0123456789")
        d.find_element(By.ID, "use-key").click()
        wait_for(lambda: d.find_element(By.ID, "style").get_attribute("value"), 20, "styles")
        d.find_element(By.ID, "size").send_keys("256")
        d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
        wait_rendered(d)
        assert Image.open(io.BytesIO(shown_image(d))).size == (256, 256)
        d.get_log("browser")  # the first, refused requests are logged by the browser itself
    finally:
        d.quit()
        service.stop()


def test_colour_by_chain_and_a_transparent_background(service, page):
    d = page
    d.find_element(By.ID, "file").send_keys(str(EXAMPLE.resolve()))
    n = wait_rendered(d)
    d.find_element(By.ID, "color-mode").send_keys("by chain")
    n = wait_rendered(d, n)
    d.find_element(By.ID, "transparent").click()
    wait_rendered(d, n)
    assert "color_by=chain" in d.current_url and "background=transparent" in d.current_url
    shown = Image.open(io.BytesIO(shown_image(d)))
    assert shown.mode == "RGBA"
    reported = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    style = d.find_element(By.ID, "style").get_attribute("value")
    status, png, _ = api_render(service, EXAMPLE, {
        "style": style, "viewport": reported, "color_by": "chain", "color_strength": 0.5,
        "color_blend": 8, "background": "transparent"})
    assert status == 200
    assert shown.tobytes() == Image.open(io.BytesIO(png)).tobytes()
    # Corners are empty: alpha 0 there.
    assert shown.getpixel((0, 0))[3] == 0
    d.save_screenshot(str(SHOTS / "page-transparent.png"))


def test_the_model_slider_renders_another_model_of_an_ensemble(service, page):
    d = page
    nmr = (ROOT / "../shared/structures/frames/2juy_nmr_24models.pdb").resolve()
    d.find_element(By.ID, "size").send_keys("256")
    d.find_element(By.ID, "file").send_keys(str(nmr))
    n = wait_rendered(d)
    slider = d.find_element(By.ID, "frame")
    assert slider.is_displayed() and slider.get_attribute("max") == "23"
    for _ in range(5):
        slider.send_keys(Keys.ARROW_RIGHT)  # keyboard: each step is a change
    n = wait_rendered(d, n)
    wait_for(lambda: body_attr(d, "state") == "rendered" and "frame=5" in d.current_url, 30, "model 6")
    assert d.find_element(By.ID, "frame-out").text == "6 / 24"
    reported = json.loads(d.find_element(By.ID, "viewport").get_attribute("value"))
    style = d.find_element(By.ID, "style").get_attribute("value")
    status, png, _ = api_render(service, nmr, {"style": style, "size": 256, "viewport": reported, "frame": 5})
    assert status == 200
    wait_for(lambda: pixels(shown_image(d)) == pixels(png), 30, "the page to show model 6 as the API renders it")
