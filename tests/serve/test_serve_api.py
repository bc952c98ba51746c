"""Every endpoint of `sabat serve` (docs/serve.md) against a running server,
every error answer, the Tawhiri response shape against Tawhiri's documented
example responses (tests/data/serve), cancellation, the job limit (429) and
a client that disconnects mid-stream.

usage: test_serve_api.py SABAT_BINARY SOURCE_DIR"""
import collections
import json
import os
import socket
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Server  # noqa: E402

binary, source = sys.argv[1], sys.argv[2]
ref_dir = os.path.join(source, "tests", "data", "serve")
s = Server(binary, source, "--jobs", "1", "--queue", "1", "--threads", "2", "--max-members", "500")
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def error_of(path, method="GET", body=None, expect=400, contains=None, headers=None):
    status, _, raw = s.request(path, method, body, headers)
    try:
        doc = json.loads(raw)
    except ValueError:
        doc = {}
    check(status == expect, f"{method} {path} {str(body)[:60]}: HTTP {status}, expected {expect}")
    msg = json.dumps(doc)
    check("error" in doc, f"{method} {path}: no error object in {msg[:200]}")
    if contains:
        check(contains in msg, f"{method} {path}: '{contains}' not in {msg[:300]}")
    return doc


GFS = "ensembles/gfs-2011-01-15-ensemble.toml"
try:
    # --- basics
    h = s.json("/api/health")
    check(h["status"] == "ok", "health")
    ex = s.json("/api/examples")["examples"]
    kinds = {e["example"]: e["kind"] for e in ex}
    check(kinds.get(GFS) == "ensemble" and kinds.get("ensembles/ny-alesund-2019-window.toml") == "window",
          f"examples {kinds}")
    check(s.json("/api/files")["files"] == [], "no result files yet")
    st, hdr, page = s.request("/")
    check(st == 200 and b"leaflet.js" in page and "text/html" in hdr["Content-Type"], "index page")
    st, _, js = s.request("/static/vendor/leaflet/leaflet.js")
    check(st == 200 and len(js) > 100000, "vendored leaflet")

    # --- coastlines (GSHHG)
    c = s.json("/api/coastlines?bbox=76,81,10,30&resolution=l")
    levels = {f["properties"]["level"] for f in c["features"]}
    check(1 in levels and not c["truncated"], f"coastlines levels {levels}")
    pts = [p for f in c["features"] for line in f["geometry"]["coordinates"] for p in line]
    # The pieces of the bins (10 degrees at low resolution) that overlap the box.
    check(all(9.99 <= p[0] <= 30.01 and 69.99 <= p[1] <= 90.0 for p in pts) and len(pts) > 500,
          f"coastline points inside the bins of the box ({len(pts)})")
    error_of("/api/coastlines?bbox=81,76,10,30", contains="bbox")
    error_of("/api/coastlines?resolution=f", contains="resolution")

    # --- an ensemble run: submit, follow (SSE), results
    j = s.json("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 12, "seed": 7}},
               expect=202)
    run = j["id"]
    check(j["state"] in ("queued", "running") and j["total"] == 12, f"submitted {j}")
    error_of(f"/api/runs/{run}/summary", expect=409, contains="NotDone") if j["state"] != "done" else None
    # Server-sent events until "event: end".
    sock = socket.create_connection(("127.0.0.1", s.port), timeout=60)
    sock.sendall(f"GET /api/runs/{run}/events HTTP/1.1\r\nHost: x\r\n\r\n".encode())
    s.requested.add(("GET", f"/api/runs/{run}/events"))
    buf = b""
    t0 = time.time()
    while b"event: end" not in buf and time.time() - t0 < 90:
        chunk = sock.recv(65536)
        if not chunk:
            break
        buf += chunk
    sock.close()
    text = buf.decode(errors="replace")
    check("text/event-stream" in text and "event: progress" in text and "event: end" in text,
          f"SSE stream: {text[:300]}")
    last = json.loads(text.split("event: end\ndata: ")[1].split("\n")[0])
    check(last["state"] == "done" and last["done"] == 12 and last["fraction"] == 1.0, f"end event {last}")
    check(last["rate_per_s"] > 0 and last["eta_s"] == 0, "rate and ETA")
    summary = s.json(f"/api/runs/{run}/summary")
    check(summary["file_type"] == "sabat-ensemble" and summary["n_members"] == 12 and summary["seed"] == 7,
          f"summary {summary.get('n_members')} {summary.get('seed')}")
    members = s.json(f"/api/runs/{run}/members")["members"]
    landed = [m for m in members if m.get("landing_lat_deg") is not None]
    check(len(members) == 12 and all("sampled" in m and "drag.K_CD" in m["sampled"] for m in members),
          "member table with the sampled parameters")
    g = s.json(f"/api/runs/{run}/geojson")
    kinds = collections.Counter(f["properties"]["kind"] for f in g["features"])
    check(kinds["landing"] == len(landed) == summary["landing"]["n"], f"landing points {kinds} {len(landed)}")
    check(kinds["track"] == 12 and kinds["launch"] == 1 and kinds["mean_landing"] == 1, f"tracks {kinds}")
    prob = [f for f in g["features"] if f["properties"]["kind"] == "probability_cell"]
    check(prob and abs(sum(f["properties"]["probability"] for f in prob) - 1.0) < 1e-9,
          "probability cells sum to 1")
    pe = sorted(f["properties"]["probability"] for f in g["features"]
                if f["properties"]["kind"] == "ellipse" and "probability" in f["properties"])
    check(pe == [0.5, 0.9], f"50/90 % ellipses {pe}")
    b = s.json(f"/api/runs/{run}/bands")
    check(len(b["t_s"]) == len(b["altitude_mean"]) and len(b["altitude_percentiles"]) == len(b["percentiles"]),
          "bands")
    st, hdr, raw = s.request(f"/api/runs/{run}/download")
    check(st == 200 and raw[:8] == b"\x89HDF\r\n\x1a\n", "HDF5 download")
    files = s.json("/api/files")["files"]
    check(len(files) == 1 and files[0]["path"] == f"results/{run}.h5", f"files {files}")
    check(s.json(f"/api/files/summary?path=results/{run}.h5")["n_members"] == 12, "open a result file")
    runs = s.json("/api/runs")["runs"]
    check([r["id"] for r in runs] == [run], "run list")

    # --- a window run from the shipped window file, shortened by the request's config
    w = s.json("/api/runs", "POST", {"kind": "window", "example": "ensembles/ny-alesund-2019-window.toml",
                                     "config": {"members": 4, "candidates": {"from": "2019-01-01T12:00:00Z",
                                                                             "to": "2019-01-03T12:00:00Z"}}},
               expect=202)
    wj = s.wait_run(w["id"])
    check(wj["state"] == "done" and wj["total"] == 3, f"window run {wj}")
    ws = s.json(f"/api/runs/{w['id']}/summary")
    check(ws["file_type"] == "sabat-window" and len(ws["candidates"]) == 3 and
          all("deciding_risk" in c and isinstance(c["go"], bool) for c in ws["candidates"]), "candidate table")
    wg = s.json(f"/api/runs/{w['id']}/geojson?candidate=1")
    wk = collections.Counter(f["properties"]["kind"] for f in wg["features"])
    check(wg["candidate"] == 1 and wk["recovery_area"] >= 1 and wk["forbidden_zone"] >= 1, f"window map {wk}")
    error_of(f"/api/runs/{w['id']}/geojson?candidate=9", expect=422, contains="candidate 9")
    error_of(f"/api/runs/{w['id']}/geojson?candidate=x", expect=422, contains="candidate")

    # --- bad submissions: 400 with a message, the server keeps running
    error_of("/api/runs", "POST", b"{not json", contains="not valid JSON")
    error_of("/api/runs", "POST", [1, 2], contains="JSON object")
    error_of("/api/runs", "POST", {"kind": "rocket", "example": GFS}, contains="rocket")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "colour": 1}, contains="colour")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"bogus": 3}}, contains="bogus")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": "many"}},
             contains="members")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 10**9}},
             contains="at most 500")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 2**70}},
             contains="members")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": None}},
             contains="members")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 0}},
             contains="members")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS,
                                   "config": {"uncertain": [{"name": "gas.free_lift", "distribution": "normal",
                                                             "mean": 0.2, "sigma": -1}]}}, contains="sigma")
    error_of("/api/runs", "POST", {"kind": "ensemble", "config": {"members": 3}}, contains="flight")
    # Path traversal and files outside the data folder.
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": "../../../etc/passwd.toml"},
             contains="inside the data folder")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": "/etc/hosts"}, contains="inside the data folder")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"flight": "/etc/passwd"}},
             contains="inside the data folder")
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"flight": "../../../../etc/x.toml"}},
             contains="inside the data folder")
    error_of("/api/files/summary?path=../../../../etc/passwd", expect=403, contains="outside")
    error_of("/api/files/download?path=%2e%2e/%2e%2e/%2e%2e/etc/passwd", expect=403, contains="outside")
    error_of("/api/files/download?path=/etc/passwd", expect=403, contains="outside")
    error_of("/api/files/summary?path=ensembles/gfs-2011-01-15.toml", expect=404)
    error_of("/api/files/summary", contains="path")
    st, _, raw = s.request("/static/../../../../etc/passwd")
    check(st == 404 and b"root:" not in raw, f"static traversal: {st}")
    st, _, raw = s.request("/static/%2e%2e/%2e%2e/%2e%2e/%2e%2e/etc/passwd")
    check(st == 404 and b"root:" not in raw, f"static encoded traversal: {st}")
    # Limits: body, query string; unknown runs; wrong methods.
    error_of("/api/runs", "POST", b"{" + b" " * (300 * 1024) + b"}", expect=413)
    error_of("/api/v1/?launch_latitude=" + "1" * 5000, expect=414)
    error_of("/api/runs/nosuchrun", expect=404)
    error_of("/api/runs/nosuchrun", "DELETE", expect=404)
    error_of("/api/runs/nosuchrun/geojson", expect=404)
    error_of(f"/api/runs/{run}?wait=99", contains="wait")
    check(s.alive(), "the server survived the bad requests")

    # --- the job limit (1 running + 1 queued), then cancellation
    a = s.json("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 400}}, expect=202)
    bq = s.json("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 400}}, expect=202)
    error_of("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 4}}, expect=429,
             contains="limit")
    cq = s.json(f"/api/runs/{bq['id']}/cancel", "POST", expect=202)
    check(cq["state"] == "cancelled", f"queued run cancelled at once: {cq['state']}")
    t0 = time.time()
    while s.json(f"/api/runs/{a['id']}")["state"] == "queued" and time.time() - t0 < 20:
        time.sleep(0.2)
    time.sleep(1.0)
    s.json(f"/api/runs/{a['id']}", "DELETE", expect=202)
    t_cancel = time.time()
    aj = s.wait_run(a["id"], timeout=60)
    check(aj["state"] == "cancelled" and aj["done"] < aj["total"], f"running run cancelled: {aj}")
    print(f"cancel: the running run stopped {time.time() - t_cancel:.2f} s after DELETE, "
          f"at {aj['done']}/{aj['total']} members")
    check(not os.path.exists(os.path.join(s.data, "results", a["id"] + ".h5")), "no result of a cancelled run")
    check(not [f for f in os.listdir(os.path.join(s.data, "results")) if "partial" in f], "no partial file")

    # --- a client that disconnects mid-stream (SSE, a download), then the server still answers
    x = s.json("/api/runs", "POST", {"kind": "ensemble", "example": GFS, "config": {"members": 60}}, expect=202)
    for path in (f"/api/runs/{x['id']}/events", f"/api/runs/{run}/download"):
        sock = socket.create_connection(("127.0.0.1", s.port), timeout=10)
        sock.sendall(f"GET {path} HTTP/1.1\r\nHost: x\r\n\r\n".encode())
        sock.recv(200)
        sock.close()
    time.sleep(1.5)
    check(s.alive() and s.json("/api/health")["status"] == "ok", "alive after a client went away")
    check(s.wait_run(x["id"])["state"] == "done", "the run whose stream was dropped completed")

    # --- Tawhiri /api/v1/
    ref = json.load(open(os.path.join(ref_dir, "tawhiri-standard-response.json")))
    ref_err = json.load(open(os.path.join(ref_dir, "tawhiri-error-response.json")))
    q = ("launch_latitude=78.925&launch_longitude=11.922&launch_datetime=2011-01-15T13%3A00%3A00%2B01:00"
         "&ascent_rate=5&burst_altitude=30000&descent_rate=10&launch_altitude=0")
    t = s.json("/api/v1/?" + q)

    def shape(v):
        if isinstance(v, dict):
            return {k: shape(x) for k, x in v.items()}
        if isinstance(v, list):
            return [shape(v[0])] if v else []
        return "number" if isinstance(v, (int, float)) and not isinstance(v, bool) else type(v).__name__

    check(set(t) == set(ref), f"fragments {set(t)} vs {set(ref)}")
    check(shape(t["prediction"]) == shape(ref["prediction"]), "prediction shape as Tawhiri's")
    check([p["stage"] for p in t["prediction"]] == [p["stage"] for p in ref["prediction"]], "stage names")
    check(shape(t["metadata"]) == shape(ref["metadata"]), "metadata shape")
    check(set(ref["request"]) <= set(t["request"]) and
          all(shape(t["request"][k]) == shape(ref["request"][k]) for k in ref["request"]),
          f"request echo keys {sorted(t['request'])}")
    check(t["request"]["launch_datetime"] == "2011-01-15T12:00:00Z", "offset launch time echoed in UTC")
    check(t["request"]["dataset"] == "2011-01-10T12:00:00Z", "dataset = the GFS run")
    asc, desc = t["prediction"]
    check(asc["trajectory"][0]["altitude"] == 0.0 and abs(asc["trajectory"][-1]["altitude"] - 30000) < 1e-6,
          "ascent from launch to burst")
    check(asc["trajectory"][-1] == desc["trajectory"][0], "descent starts where the ascent ends")
    fl = s.json("/api/v1/?profile=float_profile&launch_latitude=78.925&launch_longitude=11.922"
                "&launch_datetime=2011-01-15T12:00:00Z&ascent_rate=5&float_altitude=25000"
                "&stop_datetime=2011-01-15T18:00:00Z")
    check([p["stage"] for p in fl["prediction"]] == ["ascent", "float"] and
          fl["prediction"][1]["trajectory"][-1]["datetime"] == "2011-01-15T18:00:00Z", "float profile")
    st, _, raw = s.request("/api/v1/?launch_latitude=50.0&launch_longitude=0.01")
    e = json.loads(raw)
    check(st == 400 and shape(e) == shape(ref_err) and e["error"] == ref_err["error"],
          f"missing parameter error as Tawhiri's: {e}")
    for bad, typ, code in ((q + "&dataset=2020-01-01T00:00:00Z", "InvalidDatasetException", 404),
                           (q.replace("ascent_rate=5", "ascent_rate=-3"), "RequestException", 400),
                           (q + "&profile=zeppelin", "RequestException", 400)):
        st, _, raw = s.request("/api/v1/?" + bad)
        e = json.loads(raw)
        check(st == code and e["error"]["type"] == typ and set(e) == {"error", "metadata"}, f"{bad}: {st} {str(e)[:200]}")
    st, _, raw = s.request("/api/v1/?" + q.replace("2011-01-15T13", "2011-03-15T13"))
    check(st == 400 and "does not cover" in json.loads(raw)["error"]["description"], "launch outside the data")
    # The extension: a zero-pressure ensemble's mean track and landing spread.
    zp = s.json("/api/v1/?profile=sabat_zero_pressure&launch_latitude=78.925&launch_longitude=11.922"
                "&launch_datetime=2011-01-15T12:00:00Z&members=8")
    stages = [p["stage"] for p in zp["prediction"]]
    check(stages[:2] == ["ascent", "float"] and zp["landing_spread"]["members"] == 8 and
          len(zp["landing_spread"]["ellipses"]) == 2, f"zero-pressure profile {stages} {zp['landing_spread']}")
    top = max(p["altitude"] for st_ in zp["prediction"] for p in st_["trajectory"])
    check(25000 < top < 35000, f"zero-pressure mean float altitude {top}")
    check(s.alive(), "server alive at the end")

    # Start-up errors: exit 2 with the option named; the port is not shared.
    import subprocess
    for args, words in ((["--data", "/nonexistent"], "--data"), (["--data", s.data, "--port", str(s.port)], "cannot listen"),
                        (["--data", s.data, "--bind", "192.0.2.1", "--port", "0"], "cannot listen")):
        r = subprocess.run([binary, "serve", *args], capture_output=True, text=True, timeout=20)
        check(r.returncode == 2 and words in r.stderr, f"serve {args}: exit {r.returncode} {r.stderr!r}")

    # Every path and method of docs/openapi.yaml was exercised above.
    import re
    spec = open(os.path.join(source, "docs", "openapi.yaml")).read().split("\npaths:\n")[1]
    path = None
    for line in spec.splitlines():
        m = re.match(r"^  (/\S*):$", line)
        if m:
            path = m.group(1)
            continue
        m = re.match(r"^    (get|post|delete):", line)
        if m and path:
            rx = re.escape(path).replace(r"\{id\}", "[A-Za-z0-9-]+").replace(
                r"\{view\}", "(summary|bands|members|geojson|download)") + "$"
            hit = any(meth == m.group(1).upper() and re.match(rx, p) for meth, p in s.requested)
            check(hit, f"documented {m.group(1).upper()} {path} was not tested")
finally:
    s.stop()

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all serve API checks passed")
