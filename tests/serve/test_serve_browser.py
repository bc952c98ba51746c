"""The page of `sabat serve` in headless Chromium (Debian `chromium`): it
loads without console errors, draws one marker per landing and the 50/90 %
ellipses of a result, the window's zones and candidate table, the form
starts a run whose progress reaches 100 % and whose result it then shows,
and a screenshot is taken. The page writes its state into #sabat-status
(app.js), read here from Chromium's --dump-dom. Skipped (exit 77) when
Chromium is not installed.

usage: test_serve_browser.py SABAT_BINARY SOURCE_DIR
SABAT_SCREENSHOT=PATH also keeps the screenshot (docs/img/serve-page.png)."""
import collections
import html
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Server  # noqa: E402

chromium = os.environ.get("SABAT_CHROMIUM") or shutil.which("chromium")
if not chromium:
    print("chromium is not installed: skipped")
    sys.exit(77)

binary, source = sys.argv[1], sys.argv[2]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


profile = tempfile.mkdtemp(prefix="sabat-chromium-")


def browser(url, *args, budget_ms=60000):
    cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
           f"--user-data-dir={profile}", "--hide-scrollbars", "--window-size=1280,800",
           f"--virtual-time-budget={budget_ms}", *args, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120)


def page_state(url):
    out = browser(url, "--dump-dom").stdout
    m = re.search(r'<pre id="sabat-status"[^>]*>(.*?)</pre>', out, re.S)
    if not m:
        failures.append(f"no #sabat-status in the page of {url}")
        return {}, out
    return json.loads(html.unescape(m.group(1))), out


s = Server(binary, source, "--threads", "2")
try:
    run = s.json("/api/runs", "POST", {"kind": "ensemble", "example": "ensembles/gfs-2011-01-15-ensemble.toml",
                                       "config": {"members": 12}}, expect=202)
    j = s.wait_run(run["id"])
    file = j["result"]["file"]
    members = s.json(f"/api/runs/{run['id']}/members")["members"]
    n_land = sum(1 for m in members if m.get("landing_lat_deg") is not None)
    g = s.json(f"/api/runs/{run['id']}/geojson")
    kinds = collections.Counter(f["properties"]["kind"] for f in g["features"])

    clicked = next(m["id"] for m in members if m.get("landing_lat_deg") is not None)
    st, dom = page_state(f"{s.url}/?file={file}&click={clicked}")
    check(st.get("ready") is True, f"page ready: {st}")
    check(st.get("errors") == [], f"console errors: {st.get('errors')}")
    check(st.get("landings") == n_land and n_land > 0, f"landing markers {st.get('landings')} vs {n_land}")
    check(st.get("ellipses") == 2, f"ellipses {st.get('ellipses')}")
    check(st.get("tracks") == 12, f"tracks {st.get('tracks')}")
    check(st.get("cells") == kinds["probability_cell"] > 0, f"probability cells {st.get('cells')}")
    check(st.get("coastlines", 0) >= 1, "coastlines drawn")
    check("<polyline" in dom and "chart-alt" in dom, "altitude band chart drawn")
    panel = dom.split('id="member"')[1].split("</section>")[0]
    check(st.get("member_shown") == clicked and "drag.K_CD" in panel and "landing_lat_deg" in panel,
          f"a click on member {clicked}'s landing shows its parameters")
    print("ensemble page:", st)

    w = s.json("/api/runs", "POST", {"kind": "window", "example": "ensembles/ny-alesund-2019-window.toml",
                                     "config": {"members": 4, "candidates": {"from": "2019-01-01T12:00:00Z",
                                                                             "to": "2019-01-03T12:00:00Z"}}},
               expect=202)
    wj = s.wait_run(w["id"])
    st, dom = page_state(f"{s.url}/?file={wj['result']['file']}&candidate=1")
    check(st.get("ready") is True and st.get("errors") == [], f"window page {st}")
    check(st.get("candidate") == 1 and st.get("zones", 0) >= 2, f"window zones {st}")
    rows = re.findall(r'<tr class="(?:go|nogo)', dom)
    check(len(rows) == 3, f"candidate table rows {len(rows)}")
    print("window page:", st)

    st, _ = page_state(f"{s.url}/?autorun=ensembles/gfs-2011-01-15-ensemble.toml&members=8")
    r = st.get("run") or {}
    check(r.get("state") == "done" and r.get("fraction") == 1 and r.get("done") == 8,
          f"form run progress {r}")
    check(st.get("ready") is True and st.get("errors") == [] and st.get("tracks") == 8,
          f"form run result shown {st}")
    print("form run:", st)

    shot = os.path.join(profile, "page.png")
    browser(f"{s.url}/?file={file}", f"--screenshot={shot}", budget_ms=20000)
    data = open(shot, "rb").read() if os.path.exists(shot) else b""
    check(data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20000, f"screenshot ({len(data)} bytes)")
    if os.environ.get("SABAT_SCREENSHOT") and data:
        shutil.copyfile(shot, os.environ["SABAT_SCREENSHOT"])
        print("screenshot:", os.environ["SABAT_SCREENSHOT"])
finally:
    s.stop()
    shutil.rmtree(profile, ignore_errors=True)

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all browser checks passed")
