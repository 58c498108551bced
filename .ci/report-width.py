#!/usr/bin/env python3
"""report.html in a real browser: headless Chromium at 1400 px wide lays out the report of a
six-controller compare over 4 seeds (the widest tables smcbench writes) and the page must not
scroll sideways (document scrollWidth <= clientWidth); every table scrolls inside itself.

    .ci/report-width.py [path/to/smcbench]      (needs /usr/bin/chromium)

Writes a screenshot (report-1400.png) into the scratch directory it prints."""
import os
import re
import shutil
import subprocess
import sys
import tempfile

exe = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else shutil.which("smcbench")
chromium = shutil.which("chromium") or "/usr/bin/chromium"
work = tempfile.mkdtemp(prefix="report-width-")
subprocess.run(
    [exe, "compare", "--seeds", "4", "--controllers", "tsm,es-sosmc,twisting,super-twisting,smc1,pd",
     "--out", os.path.join(work, "out")],
    check=True, capture_output=True, timeout=600,
)
page = open(os.path.join(work, "out", "report.html"), encoding="utf-8").read()
probe = ("<script>document.body.setAttribute('data-widths', "
         "document.documentElement.scrollWidth + ' ' + document.documentElement.clientWidth);</script>")
assert "</body>" in page
harness = os.path.join(work, "harness.html")
with open(harness, "w", encoding="utf-8") as f:
    f.write(page.replace("</body>", probe + "</body>"))
flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--user-data-dir=" + os.path.join(work, "profile"), "--window-size=1400,1000"]
dom = subprocess.run([chromium, *flags, "--dump-dom", "file://" + harness],
                     capture_output=True, text=True, timeout=120).stdout
m = re.search(r'data-widths="(\d+) (\d+)"', dom)
if not m:
    sys.exit(f"report-width: Chromium gave no layout (is {chromium} installed?)")
scroll, client = int(m.group(1)), int(m.group(2))
subprocess.run([chromium, *flags, "--screenshot=" + os.path.join(work, "report-1400.png"),
                "file://" + os.path.join(work, "out", "report.html")], capture_output=True, timeout=120)
print(f"report-width: at 1400 px the page is {scroll} px wide in a {client} px viewport ({work})")
if scroll > client:
    sys.exit("report-width: FAILED, report.html scrolls sideways")
