"""Headless Chromium for the web-leaderboard test and its screenshot script.

Debian's ``chromium`` and ``chromium-driver`` (``.ci/run`` installs them), driven by
selenium with the driver's path given, so Selenium Manager never looks anything up or
downloads a driver. Missing binaries fail the test unless ``SOFTGRASP_SKIP_BROWSER=1``
opts out explicitly.
"""

from __future__ import annotations

import os
import pathlib
import shutil

SKIP_VARIABLE = "SOFTGRASP_SKIP_BROWSER"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage")  # fmt: skip


def binaries() -> tuple[str | None, str | None]:
    """Paths of the chromium and chromedriver executables (None where missing)."""
    return shutil.which("chromium"), shutil.which("chromedriver")


def chromium(user_data_dir: pathlib.Path, width: int = 1400, height: int = 1000):
    """A headless Chromium WebDriver with a fresh profile in ``user_data_dir``, logging the
    browser console (``driver.get_log("browser")``)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser, driver = binaries()
    if browser is None or driver is None:
        raise RuntimeError(
            "chromium and chromedriver are needed (apt-get install chromium chromium-driver, as .ci/run does); "
            f"set {SKIP_VARIABLE}=1 to skip the browser test"
        )
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for flag in (*FLAGS, f"--user-data-dir={user_data_dir}", f"--window-size={width},{height}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(options=options, service=Service(executable_path=driver))


def skip_requested() -> bool:
    return os.environ.get(SKIP_VARIABLE) == "1"
