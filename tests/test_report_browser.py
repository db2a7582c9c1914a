"""The report in a real browser: headless Chromium opens it from file:// and every control works.

Needs Debian's chromium + chromium-driver and PyPI selenium (tools/bootstrap.sh installs them when
it runs as root); without them the test is skipped and says why."""

import io
import time

import numpy as np
import pytest
from chromium import severe, started_or_skip

from compare.lecture import report


@pytest.fixture(scope="module")
def page(tmp_path_factory, store):
    out = tmp_path_factory.mktemp("browser")
    path = report.write([], out, quality="draft", sections=["phong", "reflectance"], store=store)
    driver = started_or_skip()
    yield driver, path
    driver.quit()


def shot(driver) -> np.ndarray:
    import matplotlib.image
    return matplotlib.image.imread(io.BytesIO(driver.get_screenshot_as_png()), format="png")[..., :3]


def changed(before, after) -> float:
    return float(np.abs(after - before).max())


def test_controls_change_the_picture_without_console_errors(page):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    driver, path = page
    driver.get(path.as_uri())
    assert severe(driver) == []
    # follow a link: the header's link to the Phong section scrolls to it
    driver.find_element(By.CSS_SELECTOR, 'header a[href="#phong"]').click()
    time.sleep(0.2)
    assert driver.execute_script("return location.hash") == "#phong"
    figure = driver.find_element(By.CSS_SELECTOR, "#phong-ambient .cmp")
    driver.execute_script("arguments[0].scrollIntoView({block: 'start'})", figure)
    driver.execute_script("window.scrollBy(0, -80)")
    time.sleep(0.3)
    base = shot(driver)
    # the wipe: move it from 50 % to 5 %
    wipe = figure.find_element(By.CSS_SELECTOR, ".wipe")
    driver.execute_script("arguments[0].value = 5; arguments[0].dispatchEvent(new Event('input'))", wipe)
    time.sleep(0.2)
    wiped = shot(driver)
    assert changed(base, wiped) > 0.05
    # flicker: hold the button, the picture shows B; release, back to the wipe
    flicker = figure.find_element(By.CSS_SELECTOR, ".flicker")
    driver.execute_script("arguments[0].value = 95; arguments[0].dispatchEvent(new Event('input'))", wipe)
    time.sleep(0.2)
    before_hold = shot(driver)
    ActionChains(driver).click_and_hold(flicker).perform()
    time.sleep(0.2)
    held = shot(driver)
    ActionChains(driver).release(flicker).perform()
    time.sleep(0.2)
    released = shot(driver)
    assert changed(before_hold, held) > 0.05
    assert changed(held, released) > 0.05
    # the page-wide exposure: +2 EV brightens the renders
    ev = driver.find_element(By.ID, "ev")
    driver.execute_script("arguments[0].value = 2; arguments[0].dispatchEvent(new Event('input'))", ev)
    time.sleep(0.3)
    brighter = shot(driver)
    assert changed(released, brighter) > 0.05
    assert brighter.mean() > released.mean()
    assert driver.find_element(By.ID, "ev-value").text == "+2.0 EV"
    # the parameter slider swaps the precomputed images
    slider = driver.find_element(By.CSS_SELECTOR, "#reflectance-exponent .param input")
    image = driver.find_element(By.CSS_SELECTOR, "#reflectance-exponent .param img")
    first = image.get_attribute("src")
    driver.execute_script("arguments[0].value = 3; arguments[0].dispatchEvent(new Event('input'))", slider)
    assert image.get_attribute("src") != first
    # click to zoom: the overlay opens with the image at a whole multiple of its size
    render = driver.find_element(By.CSS_SELECTOR, "#phong-terms img.render")
    driver.execute_script("arguments[0].click()", render)
    overlay = driver.find_element(By.ID, "zoom")
    assert overlay.is_displayed()
    zoomed = driver.find_element(By.ID, "zoom-img")
    natural = driver.execute_script("return arguments[0].naturalWidth", render)
    width = driver.execute_script("return parseFloat(arguments[0].style.width)", zoomed)
    assert width >= natural and width % natural == 0
    assert severe(driver) == []


FIGURE_BOX = """
const slide = document.querySelector('.slide.current');
const boxes = Array.from(slide.querySelectorAll('.media img')).map(i => i.getBoundingClientRect());
if (!boxes.length) return null;
const top = Math.min(...boxes.map(b => b.top)), bottom = Math.max(...boxes.map(b => b.bottom));
const left = Math.min(...boxes.map(b => b.left)), right = Math.max(...boxes.map(b => b.right));
return [slide.id, slide.dataset.kind, bottom - top, right - left, window.innerWidth, window.innerHeight];
"""


def test_slides_move_with_the_arrow_keys_and_each_figure_fills_the_screen(page):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    driver, path = page
    driver.set_window_size(1280, 720)
    inner = driver.execute_script("return [window.innerWidth, window.innerHeight]")
    driver.set_window_size(1280 + 1280 - inner[0], 720 + 720 - inner[1])     # the page's own 1280x720
    driver.get((path.parent / "slides.html").as_uri())
    time.sleep(0.5)
    assert severe(driver) == []
    count = len(driver.find_elements(By.CSS_SELECTOR, ".slide"))
    assert count > 6
    seen, measured = [], 0
    body = driver.find_element(By.TAG_NAME, "body")
    for _ in range(count):
        box = driver.execute_script(FIGURE_BOX)
        current = driver.execute_script("return document.querySelector('.slide.current').id")
        seen.append(current)
        if box is not None:
            _, kind, height, width, w, h = box
            assert (w, h) == (1280, 720)
            assert kind == "figure"
            # the figure fills 70 % of the screen's height, or its whole width where it is wider than tall
            assert height >= 0.7 * h or width >= 0.9 * w, (current, box)
            measured += 1
        body.send_keys(Keys.ARROW_RIGHT)
        time.sleep(0.05)
    assert seen == [f"slide-{i}" for i in range(1, count + 1)]          # → visits every slide once, in order
    assert measured >= 5
    body.send_keys(Keys.ARROW_LEFT)
    assert driver.execute_script("return document.querySelector('.slide.current').id") == f"slide-{count - 1}"
    assert severe(driver) == []


def test_a_claims_check_is_closed_until_a_click_opens_it(page):
    """On the report and on the slides, a claim's rule and numbers stay hidden under its sentence until its
    "check" is clicked (REVIEW2, problem 14: the claims read as prose)."""
    from selenium.webdriver.common.by import By
    driver, path = page
    driver.set_window_size(1280, 720)
    for where in (path, path.parent / "slides.html"):
        driver.get(where.as_uri())
        number = driver.execute_script("""const check = document.querySelector('details.check');
            const slides = Array.from(document.querySelectorAll('.slide'));
            return check && slides.length ? slides.indexOf(check.closest('.slide')) + 1 : 0;""")
        if number:                     # the slides: open the one that holds it
            driver.get("about:blank")
            driver.get(f"{where.as_uri()}#{number}")
        time.sleep(0.3)
        check = driver.find_element(By.CSS_SELECTOR, "details.check")
        rule = check.find_element(By.CSS_SELECTOR, ".rule")
        summary = check.find_element(By.TAG_NAME, "summary")
        assert summary.is_displayed() and summary.text.strip().endswith("check"), where.name
        assert not check.get_property("open") and not rule.is_displayed(), where.name
        summary.click()
        time.sleep(0.1)
        assert check.get_property("open") and rule.is_displayed(), where.name
        assert " = " in rule.text, (where.name, rule.text)
        assert severe(driver) == []
