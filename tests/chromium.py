"""Headless Chromium, one way to start it: for the page tests and the explorer's benchmark.

Needs Debian's ``chromium`` + ``chromium-driver`` and PyPI ``selenium``; ``tools/bootstrap.sh``
installs them when run as root.
"""

from pathlib import Path

CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1000",
         "--allow-file-access-from-files")     # a report opened from disk loads its own images


def missing() -> str | None:
    """Why headless Chromium cannot start on this machine (one line), or None when it can."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install 'lightgap[test]')"
    for path in (CHROMIUM, DRIVER):
        if not Path(path).exists():
            return f"{path} is missing (apt-get install chromium chromium-driver; tools/bootstrap.sh does it as root)"
    return None


def start():
    """A headless Chromium WebDriver that keeps the page's console messages (see :func:`severe`)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(DRIVER), options=options)


def started_or_skip():
    """:func:`start`, or skip the calling test with the reason Chromium cannot start here."""
    import pytest
    reason = missing()
    if reason:
        pytest.skip(reason)
    return start()


def severe(driver) -> list:
    """The page's console errors so far."""
    return [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
