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
