"""Headless Chromium for the page tests and the replay benchmark, through selenium and the
system's ``chromium`` and ``chromedriver`` (Debian's ``chromium`` and ``chromium-driver``;
``make test`` installs them where they are missing and it may).

:func:`require_browser` skips a test with the reason when there is no browser, except
under CI (``CI`` set to a true value), where a missing browser fails the test instead:
CI installs one, so a skip there would hide a broken install step.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from typing import Any

__all__ = ["BrowserUnavailable", "chromium_driver", "require_browser", "CHROMIUM_FLAGS"]

#: no network, no first-run work, no sandbox (tests run as root in CI), a fresh profile each time
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-dev-shm-usage"]


class BrowserUnavailable(RuntimeError):
    """No headless Chromium can be started here (the message says why)."""


def _find(*names: str) -> str | None:
    for name in names:
        path = shutil.which(name)
        if path:
            return path
    return None


def chromium_driver(width: int = 1400, height: int = 1000) -> Any:
    """A selenium WebDriver on headless Chromium, with the browser console captured."""
    try:
        from selenium import webdriver
        from selenium.common.exceptions import WebDriverException
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        raise BrowserUnavailable("selenium is not installed (pip install -e '.[browser]')") from None
    binary = os.environ.get("BAYESARB_CHROMIUM") or _find("chromium", "chromium-browser", "google-chrome")
    driver_path = os.environ.get("BAYESARB_CHROMEDRIVER") or _find("chromedriver")
    if binary is None:
        raise BrowserUnavailable("no chromium on PATH (apt-get install chromium chromium-driver)")
    if driver_path is None:
        raise BrowserUnavailable("no chromedriver on PATH (apt-get install chromium-driver)")
    for path in (binary, driver_path):
        if not (os.path.isfile(path) and os.access(path, os.X_OK)):
            raise BrowserUnavailable(f"{path} is not an executable file")
    opts = webdriver.ChromeOptions()
    opts.binary_location = binary
    for flag in CHROMIUM_FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={tempfile.mkdtemp(prefix='bayesarb-chromium-')}")
    opts.add_argument(f"--window-size={width},{height}")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    try:
        return webdriver.Chrome(options=opts, service=Service(driver_path))
    except WebDriverException as exc:
        raise BrowserUnavailable(f"chromium did not start: {exc.msg or exc}") from None


def ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require_browser() -> Any:
    """A driver, or skip (fail under CI) with the reason there is none."""
    import pytest

    try:
        return chromium_driver()
    except BrowserUnavailable as exc:
        if ci():
            pytest.fail(f"CI is set but the browser test cannot run: {exc}")
        pytest.skip(f"no headless browser: {exc}")
