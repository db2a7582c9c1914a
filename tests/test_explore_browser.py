"""The explorer in a real browser: headless Chromium opens the page served by uvicorn and its controls work.

Uses headless Chromium (tests/chromium.py: Debian chromium + chromium-driver, PyPI
selenium); without them the test is skipped and says why."""

import io
import socket
import threading
import time

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the explore extra (starlette) is not installed")
pytest.importorskip("uvicorn", reason="the explore extra (uvicorn) is not installed")

from chromium import severe, started_or_skip  # noqa: E402

RES = 64


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    import uvicorn
    from compare.explore.app import create_app
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.bind(("127.0.0.1", 0))
    sock.listen(16)
    server = uvicorn.Server(uvicorn.Config(create_app(tmp_path_factory.mktemp("saves")), log_level="warning"))
    thread = threading.Thread(target=server.run, kwargs={"sockets": [sock]}, daemon=True)
    thread.start()
    driver = started_or_skip()
    yield driver, f"http://127.0.0.1:{sock.getsockname()[1]}/"
    driver.quit()
    server.should_exit = True
    thread.join(timeout=30)


def wait_for(predicate, seconds=90, what="condition"):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def picture(element) -> np.ndarray:
    import matplotlib.image
    return matplotlib.image.imread(io.BytesIO(element.screenshot_as_png), format="png")[..., :3]


def test_sliders_panes_wipe_and_errors_in_a_real_browser(served):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import Select
    driver, url = served
    driver.get(url)
    pane_a = driver.find_element(By.ID, "pane-a")
    label_b = driver.find_element(By.ID, "label-b")
    wait_for(lambda: pane_a.get_attribute("src"), what="the first local frame")
    Select(driver.find_element(By.ID, "param-resolution")).select_by_value(str(RES))
    spp = lambda: int(label_b.get_attribute("data-spp") or 0)               # noqa: E731
    wait_for(lambda: "64" in (pane_a.get_attribute("src") and driver.execute_script(
        "return document.getElementById('pane-a').naturalWidth + ''")), what="a 64 px frame")
    # move the wall albedo slider: the local pane's pixels change, the path pane restarts and accumulates
    driver.execute_script("window.scrollTo(0, 0)")
    before_src = pane_a.get_attribute("src")
    before = picture(pane_a)
    slider = driver.find_element(By.ID, "param-wall_albedo")
    driver.execute_script("arguments[0].value = 300; arguments[0].dispatchEvent(new Event('input'))", slider)
    wait_for(lambda: pane_a.get_attribute("src") != before_src, what="a new local frame")
    time.sleep(0.3)
    assert np.abs(picture(pane_a) - before).max() > 0.05
    first = wait_for(spp, what="a path frame")
    wait_for(lambda: spp() > first, what="the path pane's spp to grow")
    # the page's own latency marks: input, sent, received, decoded for the next paint, in that order
    marks = lambda: driver.execute_script("return window.lightgapTimings")               # noqa: E731
    wait_for(lambda: {t["pane"] for t in marks() if t["kind"] == "full"} == {"a", "b"}, what="both panes' full frames")
    timings = marks()
    assert timings and all(t["input"] <= t["sent"] <= t["received"] <= t["painted"] for t in timings), timings
    firsts = [t for t in timings if t["kind"] == "first"]
    full = [t for t in timings if t["kind"] == "full"]
    assert firsts and all(t["preview"] and t["spp"] == 1 for t in firsts)    # each pane's 1-spp preview
    assert all(t["spp"] == (16 if t["pane"] == "a" else 4) and not t["preview"] for t in full)
    # the bounce ladder on request: a row per rung, shares that grow, each with its picture
    driver.find_element(By.ID, "ask-ladder").click()
    rows = lambda: driver.find_elements(By.CSS_SELECTOR, "#ladder tbody tr")             # noqa: E731
    wait_for(lambda: len(rows()) >= 4, what="four rungs of the bounce ladder")
    cells = [[td.text for td in tr.find_elements(By.TAG_NAME, "td")] for tr in rows()]
    assert cells[0][0].startswith("path") and cells[0][1] == "100.0 %" and cells[1][0] == "max_depth 1"
    shares = [float(c[1].rstrip(" %")) for c in cells[1:]]
    assert shares == sorted(shares) and 0 < shares[0] < 100
    assert all(tr.find_element(By.TAG_NAME, "img").get_attribute("naturalWidth") == str(RES) for tr in rows())
    # the wipe moves the split between A and B
    wipe = driver.find_element(By.ID, "wipe")
    driver.execute_script("arguments[0].value = 10; arguments[0].dispatchEvent(new Event('input'))", wipe)
    assert driver.find_element(By.ID, "split").value_of_css_property("left").endswith("px")
    assert "90%" in pane_a.get_attribute("style")
    # a bad method text: the error is shown in the status line and the page keeps working
    method = driver.find_element(By.ID, "method-a")
    driver.execute_script("arguments[0].value = 'nope'; arguments[0].dispatchEvent(new Event('change'))", method)
    status = driver.find_element(By.ID, "status")
    wait_for(lambda: "error" in status.text and "nope" in status.text, what="the error in the status line")
    assert severe(driver) == []
