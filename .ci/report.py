"""Render report.html in headless Chromium and check it as a reader would.

Usage: python3 .ci/report.py DIR SCREENSHOT (a campaign output folder).
Checks: no console message (the page has no scripts, so any is an error),
every figure is an inline SVG in the rendered DOM, and the P(safe) the page
shows equals the value recomputed from runs.parquet.
"""
import re
import subprocess
import sys

import pandas as pd

folder, shot = sys.argv[1], sys.argv[2]
url = "file://" + subprocess.check_output(["realpath", folder + "/report.html"], text=True).strip()
flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         "--enable-logging=stderr", "--v=0"]
dom = subprocess.run(["chromium", *flags, "--dump-dom", url],
                     capture_output=True, text=True, timeout=120)
assert dom.returncode == 0, dom.stderr[-2000:]
console = [l for l in dom.stderr.splitlines() if "CONSOLE" in l]
assert not console, console
html = dom.stdout
figures = html.count("<figure>")
assert figures >= 3, f"{figures} figures"
inline = len(re.findall(r"<figure><svg", html))
assert inline == figures, (inline, figures)
m = re.search(r'id="p-safe" data-value="([^"]+)"', html)
assert m, "no P(safe) on the page"
df = pd.read_parquet(folder + "/runs.parquet")
modes = ["tip_over", "stroke_exceedance", "body_contact", "over_g", "sliding", "unsettled",
         "numerical_failure"]
p_safe = (~df[modes].any(axis=1)).mean()
assert abs(float(m.group(1)) - p_safe) < 1e-12, (m.group(1), p_safe)
shot_run = subprocess.run(["chromium", *flags, "--window-size=1100,2400",
                           f"--screenshot={shot}", url],
                          capture_output=True, text=True, timeout=120)
assert shot_run.returncode == 0, shot_run.stderr[-2000:]
print(f"report ok: {figures} inline figures, P(safe) {p_safe:.4f} on the page, screenshot {shot}")
