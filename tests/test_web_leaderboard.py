"""The web leaderboard in headless Chromium: it loads without console errors, lists every
entry, sorts on a header click, and shows hostile text from a results file as text.

Needs Debian's chromium and chromium-driver (installed by ``.ci/run``); without them the test
fails unless ``SOFTGRASP_SKIP_BROWSER=1`` (see ``tests/browser.py``).
"""

from __future__ import annotations

import json
import pathlib
import shutil

import pytest

import browser
from softgrasp_gym import cli

REPO = pathlib.Path(__file__).resolve().parents[1]
TASK = "SlipHold-v0"
HOSTILE = '<script>window.pwned = 1</script><img src=x onerror="window.pwned = 2">'
#: one pytest-xdist worker runs the module (``--dist loadgroup``), so the site is rendered and
#: Chromium started once
pytestmark = pytest.mark.xdist_group("web_leaderboard")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    """The shipped results plus one entry whose policy and group are markup, rendered."""
    root = tmp_path_factory.mktemp("boards")
    shutil.copytree(REPO / "leaderboards" / "specs", root / "specs")
    shutil.copytree(REPO / "leaderboards" / "results", root / "results")
    folder = root / "results" / TASK
    doc = json.loads((folder / "random.json").read_text())
    doc.update(entry="hostile", policy=HOSTILE, group='"><b>bold</b>', commit="</td><script>window.pwned=3</script>")
    (folder / "hostile.json").write_text(json.dumps(doc))
    docs = {p.stem: json.loads(p.read_text()) for p in folder.glob("*.json")}
    assert cli.main(["leaderboard", "render", "--root", str(root), "--html", str(root / "site")]) == 0
    return root / "site", docs


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    if browser.skip_requested():
        pytest.skip(f"{browser.SKIP_VARIABLE}=1: browser test skipped on request")
    if None in browser.binaries():
        pytest.fail(f"chromium or chromedriver missing (found {browser.binaries()}); install chromium and "
                    f"chromium-driver as .ci/run does, or set {browser.SKIP_VARIABLE}=1 to skip")
    chrome = browser.chromium(tmp_path_factory.mktemp("profile"))
    yield chrome
    chrome.quit()


def _column(driver, header: str) -> list[str]:
    from selenium.webdriver.common.by import By

    headers = [th.text.split(" ")[0] for th in driver.find_elements(By.CSS_SELECTOR, "#entries thead th")]
    index = headers.index(header) + 1
    return [td.get_attribute("data-value")
            for td in driver.find_elements(By.CSS_SELECTOR, f"#entries tbody tr td:nth-child({index})")]


def test_the_site_loads_lists_every_entry_and_sorts(site, driver):
    from selenium.webdriver.common.by import By

    directory, docs = site
    pages = [f"{spec.stem}.html" for spec in (REPO / "leaderboards" / "specs").glob("*.yml")]  # one per spec
    assert sorted(p.name for p in directory.iterdir()) == sorted(
        ["index.html", *pages, "leaderboard.css", "leaderboard.js", "leaderboard_schema.json"])
    driver.get((directory / "index.html").as_uri())
    driver.find_element(By.LINK_TEXT, TASK).click()
    assert driver.title == f"{TASK} leaderboard"
    assert driver.get_log("browser") == []  # no console errors, warnings or messages

    rows = driver.find_elements(By.CSS_SELECTOR, "#entries tbody tr")
    assert sorted(r.get_attribute("data-entry") for r in rows) == sorted(docs)
    assert _column(driver, "rank") == [str(i) for i in range(1, len(docs) + 1)]
    success = [float(v) for v in _column(driver, "success_rate")]
    assert success == sorted(success, reverse=True)  # ranked by the primary metric

    header = driver.find_element(By.XPATH, "//table[@id='entries']//th[starts-with(., 'mean_effort')]")
    assert header.get_attribute("tabindex") == "0"  # the script ran
    effort = sorted(d["metrics"]["mean_effort"]["value"] for d in docs.values())
    header.click()
    assert [float(v) for v in _column(driver, "mean_effort")] == effort
    assert header.get_attribute("aria-sort") == "ascending"
    header.click()
    assert [float(v) for v in _column(driver, "mean_effort")] == effort[::-1]
    driver.find_element(By.XPATH, "//table[@id='entries']//th[.='entry']").click()
    assert _column(driver, "entry") == sorted(docs)

    # each entry's spec version and commit, its plot, and the schema beside the page
    assert set(_column(driver, "spec")) == {str(d["spec_version"]) for d in docs.values()}
    assert set(_column(driver, "commit")) == {d["commit"] for d in docs.values()}
    labels = {t.text for t in driver.find_elements(By.CSS_SELECTOR, "#metrics-plot svg text")}
    assert set(docs) <= labels
    assert driver.get_log("browser") == []


def test_markup_in_a_results_file_is_shown_as_text(site, driver):
    from selenium.webdriver.common.by import By

    directory, docs = site
    driver.get((directory / f"{TASK}.html").as_uri())
    assert driver.execute_script("return window.pwned === undefined")
    row = driver.find_element(By.CSS_SELECTOR, "#entries tr[data-entry='hostile']")
    assert HOSTILE in row.text and '"><b>bold</b>' in row.text
    assert not driver.find_elements(By.CSS_SELECTOR, "#entries img, #entries b, #entries script")
    assert driver.get_log("browser") == []
