#!/usr/bin/env python3
"""Frames per second of the web page's drag preview (drawn in the browser
from /v1/atoms) in headless Debian chromium: loads a structure through the
page and times `window.prot2prot.benchPreview` (turn, project, draw), then
prints the median of several runs. Needs `make build` and `make setup`.

    .venv/bin/python scripts/page_preview_bench.py [structure ...] [--frames 120 --runs 5]
"""

import argparse
import statistics
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests/web"))
from selenium.webdriver.common.by import By  # noqa: E402

from harness import EXAMPLE, Service_, browser, wait_for, wait_rendered  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("structures", nargs="*", default=[str(EXAMPLE)])
    ap.add_argument("--frames", type=int, default=120)
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--size", default="512", help="the page's size selector (the preview draws at most 512 px)")
    a = ap.parse_args()
    service = Service_()
    d = browser()
    try:
        print(f"{'structure':<28} {'atoms':>8} {'preview fps (median)':>22} {'min':>7} {'max':>7}")
        for path in a.structures:
            d.get(service.base + "/")
            wait_for(lambda: d.find_element(By.ID, "style").get_attribute("value"), 20, "styles")
            d.find_element(By.ID, "size").send_keys(a.size)
            d.find_element(By.ID, "file").send_keys(str(Path(path).resolve()))
            wait_rendered(d, timeout=300)
            fps = [d.execute_script("return window.prot2prot.benchPreview(arguments[0])", a.frames)
                   for _ in range(a.runs)]
            n = d.execute_script("return window.prot2prot.atoms()")
            print(f"{Path(path).name:<28} {n:>8} {statistics.median(fps):>22.1f} {min(fps):>7.1f} {max(fps):>7.1f}")
    finally:
        d.quit()
        service.stop()


if __name__ == "__main__":
    main()
