"""Screenshot of a rendered leaderboard page (docs/leaderboard.png in the README).

    softgrasp leaderboard render --html leaderboards/site
    python scripts/leaderboard_screenshot.py [--page leaderboards/site/SlipHold-v0.html] [--out docs/leaderboard.png]

Headless Chromium as in the web-leaderboard test (tests/browser.py); the whole page is
captured at 1920 px width.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

import browser  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--page", type=pathlib.Path, default=ROOT / "leaderboards" / "site" / "SlipHold-v0.html")
    parser.add_argument("--out", type=pathlib.Path, default=ROOT / "docs" / "leaderboard.png")
    parser.add_argument("--width", type=int, default=1920)
    args = parser.parse_args()
    if not args.page.is_file():
        parser.error(f"--page {args.page} does not exist; run softgrasp leaderboard render --html first")
    with tempfile.TemporaryDirectory() as profile:
        driver = browser.chromium(pathlib.Path(profile), width=args.width)
        try:
            driver.get(args.page.resolve().as_uri())
            chrome = driver.execute_script("return window.outerHeight - window.innerHeight")
            height = driver.execute_script("return document.documentElement.scrollHeight")
            driver.set_window_size(args.width, height + chrome)
            errors = driver.get_log("browser")
            if errors:
                sys.exit(f"console messages on {args.page}: {errors}")
            if not driver.save_screenshot(str(args.out)):
                sys.exit(f"could not write {args.out}")
        finally:
            driver.quit()
    print(args.out)


if __name__ == "__main__":
    main()
