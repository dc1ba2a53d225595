"""Debian's chromium, headless, driven by selenium through Debian's chromedriver (README's test command installs
both): a real browser for the live view's tests. Skips with the reason where one of them is missing."""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import ROOT

ARTIFACTS = ROOT / "test-artifacts"
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
# As the workplace's probe starts it: without the background-networking flags chromium calls out to Google's hosts.
FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-background-timer-throttling", "--disable-renderer-backgrounding", "--hide-scrollbars")


def missing() -> str | None:
    """Why no browser test can run here, or None."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "no selenium (the test extra has it)"
    if CHROMIUM is None or CHROMEDRIVER is None:
        return "no chromium and chromedriver (README's test command installs Debian's chromium and chromium-driver)"
    return None


needs_browser = pytest.mark.skipif(missing() is not None, reason=missing() or "")


@contextmanager
def browser(width: int = 1280, height: int = 1700) -> Iterator[Any]:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (*FLAGS, f"--window-size={width},{height}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(30)
    driver.set_script_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()


def until(what: str, cond: Callable[[], Any], timeout_s: float = 60, every_s: float = 0.1) -> Any:
    """``cond()``'s first true value, polled; fails naming ``what`` after ``timeout_s``."""
    end = time.monotonic() + timeout_s
    last: Any = None
    while time.monotonic() < end:
        try:
            last = cond()
        except Exception as exc:  # the page between two renders: a node not there yet
            last = exc
        if last and not isinstance(last, Exception):
            return last
        time.sleep(every_s)
    raise AssertionError(f"never {what} (last: {last!r})")


def shot(driver: Any, name: str) -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    path = ARTIFACTS / name
    driver.save_screenshot(str(path))
    return path


def node_status(driver: Any, name: str) -> str | None:
    """A tree node's status as the page shows it (the class it coloured the node's drawing with)."""
    return driver.execute_script("""
        for (const g of document.querySelectorAll('#tree [data-status]')) {
          const t = g.querySelector('title');
          if (t && t.textContent.split(': ')[0] === arguments[0]) return g.dataset.status;
        }
        return null;""", name)


def stroke(driver: Any, name: str) -> str | None:
    """The colour the page drew a tree node's outline in."""
    return driver.execute_script("""
        for (const g of document.querySelectorAll('#tree [data-status]')) {
          const t = g.querySelector('title');
          if (t && t.textContent.split(': ')[0] === arguments[0]) {
            const s = g.querySelector('ellipse, polygon');
            return s ? getComputedStyle(s).stroke : null;
          }
        }
        return null;""", name)
