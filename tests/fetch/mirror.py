"""A local mirror of the forecast providers' layouts for the tests of
`sabat fetch`: built at test time from the project's own GRIB sample
(weather/gfs), with .idx / .index files generated from the messages by
ecCodes' grib_ls, and served over HTTP on 127.0.0.1 with Range support and
fault injection. No network beyond the loopback address.

As a program: python3 mirror.py serve ROOT PORT_FILE LOG_FILE FAULTS_JSON
binds 127.0.0.1 on a free port, writes the port to PORT_FILE, logs each
request as a JSON line to LOG_FILE, and exits by itself after 300 s.

Faults (FAULTS_JSON: a list of {"path": REGEX, "actions": [...]}): each
request whose path matches REGEX (re.search) takes the rule's next action, then
normal service once the list is used up. Actions: "500", "503", "404",
"429:SECONDS" (with Retry-After), "slow:SECONDS" (wait before answering),
"drop" (send half the body, then close), "short" (a Content-Length 1000
bytes longer than the body, then close), "html" (200 with an HTML page),
"always-html", "always-500" (every request).
"""

import http.server
import json
import os
import re
import socket
import socketserver
import subprocess
import sys
import threading
import time
import urllib.parse
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.normpath(os.path.join(HERE, "..", ".."))
GFS_SAMPLE = os.path.join(SOURCE, "weather", "gfs", "gfs.t12z.pgrbf120.2p5deg.grib2")

# NOAA inventory names (wgrib2) of ecCodes shortNames
NOAA_VAR = {"gh": "HGT", "t": "TMP", "u": "UGRD", "v": "VGRD", "r": "RH", "orog": "HGT",
            "sp": "PRES", "2t": "TMP", "10u": "UGRD", "10v": "VGRD", "ulwrf": "ULWRF",
            "uswrf": "USWRF", "dswrf": "DSWRF", "dlwrf": "DLWRF", "absv": "ABSV",
            "o3mr": "O3MR", "w": "VVEL", "clwmr": "CLWMR"}
# GEFS a files hold these pressure levels (hPa); b files the others.
GEFS_A_LEVELS = {10, 20, 50, 100, 200, 250, 300, 500, 700, 850, 925, 1000}


def messages(path):
    """[(offset, length, [field dicts])] of a GRIB file, from grib_ls -j."""
    out = subprocess.run(
        ["grib_ls", "-j", "-p", "offset:i,shortName,typeOfLevel,level:i,stepRange,stepType,"
         "dataDate,dataTime,totalLength", path],
        check=True, capture_output=True, text=True, timeout=60).stdout
    fields = json.loads(out)["messages"]
    size = os.path.getsize(path)
    offsets = sorted({int(f["offset"]) for f in fields})
    ends = {o: (offsets[i + 1] if i + 1 < len(offsets) else size) for i, o in enumerate(offsets)}
    msgs = []
    for o in offsets:
        msgs.append((o, ends[o] - o, [f for f in fields if int(f["offset"]) == o]))
    return msgs


def noaa_level(f):
    t, lev = f["typeOfLevel"], int(f["level"])
    if t == "isobaricInhPa":
        return f"{lev} mb"
    if t == "isobaricInPa":
        return f"{lev / 100:g} mb"
    if t == "surface":
        return "surface"
    if t == "heightAboveGround":
        return f"{lev} m above ground"
    if t == "nominalTop":
        return "top of atmosphere"
    return f"{t} {lev}"


def noaa_idx(path, rename=None):
    """The wgrib2-style inventory of a file: N[.M]:OFFSET:d=YYYYMMDDHH:VAR:LEVEL:FCST:.
    rename: {(VAR, LEVEL): NEWVAR} to make a wrong inventory."""
    lines = []
    for n, (off, _, fields) in enumerate(messages(path), start=1):
        for k, f in enumerate(fields, start=1):
            rec = f"{n}" if len(fields) == 1 else f"{n}.{k}"
            d = f"{int(f['dataDate']):08d}{int(f['dataTime']) // 100:02d}"
            var = NOAA_VAR.get(f["shortName"], f["shortName"].upper())
            level = noaa_level(f)
            if rename and (var, level) in rename:
                var = rename[(var, level)]
            st = f["stepRange"]
            if f["stepType"] == "instant":
                fc = f"{st} hour fcst"
            else:
                fc = f"{st} hour {'ave' if f['stepType'] == 'avg' else 'acc'} fcst"
            lines.append(f"{rec}:{off}:d={d}:{var}:{level}:{fc}:")
    return "\n".join(lines) + "\n"


def ecmwf_index(path, number=None):
    """ECMWF open-data JSON-lines index of a file of single-field messages."""
    lines = []
    for off, length, fields in messages(path):
        f = fields[0]
        t = f["typeOfLevel"]
        levtype = "pl" if t == "isobaricInhPa" else ("sfc" if t in ("surface", "heightAboveGround")
                                                      else "other")
        e = {"domain": "g", "date": str(f["dataDate"]), "time": f"{int(f['dataTime']):04d}",
             "expver": "0001", "class": "od", "type": "fc" if number is None else "pf",
             "stream": "oper" if number is None else "enfo", "step": str(f["stepRange"]),
             "levtype": levtype, "param": f["shortName"], "_offset": off, "_length": length}
        if levtype == "pl":
            e["levelist"] = str(f["level"])
        if number is not None:
            e["number"] = str(number)
        lines.append(json.dumps(e))
    return "\n".join(lines) + "\n"


def read(path):
    with open(path, "rb") as f:
        return f.read()


def write(path, data):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(path, mode) as f:
        f.write(data)


def run(cmd):
    subprocess.run(cmd, check=True, capture_output=True, timeout=120)


def build(root, work):
    """Builds the providers' layouts under root; originals (the files a run on
    the unfetched data uses) under work. Returns a dict of original paths."""
    os.makedirs(work, exist_ok=True)
    orig = {}
    # GFS 0.25 deg layout (the sample is 2.5 deg: the layout is what is tested)
    gfs = os.path.join(root, "gfs", "gfs.20110110", "12", "atmos", "gfs.t12z.pgrb2.0p25.f120")
    write(gfs, read(GFS_SAMPLE))
    write(gfs + ".idx", noaa_idx(gfs))
    orig["gfs"] = GFS_SAMPLE
    # inventories that do not match the messages: two labels swapped, offsets shifted
    for name, text in (("gfs-swapped", noaa_idx(gfs, rename={("HGT", "500 mb"): "TMP",
                                                            ("TMP", "500 mb"): "HGT"})),
                       ("gfs-shifted", "".join(
                           re.sub(r"^([0-9.]+):(\d+):", lambda m: f"{m.group(1)}:{int(m.group(2)) + 8}:", line)
                           + "\n" for line in noaa_idx(gfs).splitlines()))):
        bad = os.path.join(root, name, "gfs.20110110", "12", "atmos", "gfs.t12z.pgrb2.0p25.f120")
        write(bad, read(GFS_SAMPLE))
        write(bad + ".idx", text)
    # the 18 UTC cycle is being published: f000 only
    g18 = os.path.join(root, "gfs", "gfs.20110110", "18", "atmos", "gfs.t18z.pgrb2.0p25.f000")
    write(g18, read(GFS_SAMPLE))
    write(g18 + ".idx", noaa_idx(g18))
    # single-field messages (ECMWF files have one field per message)
    split = os.path.join(work, "split.grib2")
    run(["grib_copy", GFS_SAMPLE, split])
    # the ECMWF file: the fields that open data has under these names (pressure
    # levels; sp, 2t, 10u, 10v, tp at the surface), not GFS's orog, t at the
    # surface or radiation fluxes
    ecmwf_like = os.path.join(work, "ecmwf-like.grib2")
    data = read(split)
    keep = b""
    for off, length, fields in messages(split):
        f = fields[0]
        if f["typeOfLevel"] == "isobaricInhPa" or (f["shortName"], f["typeOfLevel"]) in {
                ("sp", "surface"), ("2t", "heightAboveGround"), ("10u", "heightAboveGround"),
                ("10v", "heightAboveGround"), ("tp", "surface")}:
            keep += data[off:off + length]
    write(ecmwf_like, keep)
    orig["ecmwf"] = ecmwf_like
    ec = os.path.join(root, "ecmwf", "20110110", "12z", "ifs", "0p25", "oper",
                      "20110110120000-120h-oper-fc.grib2")
    write(ec, keep)
    write(ec[:-len(".grib2")] + ".index", ecmwf_index(ec))
    # GEFS: members 1 and 2 (perturbationNumber set with grib_set), split into
    # the a (pgrb2ap5) and b (pgrb2bp5) files by pressure level
    orig["gefs"] = []
    for m in (1, 2):
        tmp = os.path.join(work, f"m{m}-instant.grib2")
        mem = os.path.join(work, f"gep{m:02d}.grib2")
        keys = f"perturbationNumber={m},typeOfEnsembleForecast=3,numberOfForecastsInEnsemble=30"
        run(["grib_set", "-w", "stepType=instant", "-s",
             "productDefinitionTemplateNumber=1," + keys, split, tmp])
        run(["grib_set", "-w", "stepType!=instant", "-s",
             "productDefinitionTemplateNumber=11," + keys, tmp, mem])
        orig["gefs"].append(mem)
        data = read(mem)
        a, b = b"", b""
        for off, length, fields in messages(mem):
            f = fields[0]
            in_b = f["typeOfLevel"] == "isobaricInhPa" and int(f["level"]) not in GEFS_A_LEVELS
            if in_b:
                b += data[off:off + length]
            else:
                a += data[off:off + length]
        d = os.path.join(root, "gefs", "gefs.20110110", "12", "atmos")
        fa = os.path.join(d, "pgrb2ap5", f"gep{m:02d}.t12z.pgrb2a.0p50.f120")
        fb = os.path.join(d, "pgrb2bp5", f"gep{m:02d}.t12z.pgrb2b.0p50.f120")
        write(fa, a)
        write(fa + ".idx", noaa_idx(fa))
        write(fb, b)
        write(fb + ".idx", noaa_idx(fb))
    # soundings: a Wyoming TEXT:LIST page (answered by the cgi-bin/sounding
    # query) and an IGRA2 period-of-record archive (zip)
    wy = os.path.join(SOURCE, "soundings", "wyoming_text_list", "72357_OUN_2023-05-22_12Z.html")
    write(os.path.join(root, "wyoming", "72357_2023-05-22_12Z.html"), read(wy))
    orig["wyoming"] = wy
    ig = os.path.join(SOURCE, "soundings", "igra2", "USM00070026-data.txt")
    zpath = os.path.join(root, "igra2", "data-por", "USM00070026-data.txt.zip")
    os.makedirs(os.path.dirname(zpath), exist_ok=True)
    with zipfile.ZipFile(zpath, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(ig, "USM00070026-data.txt")
    write(os.path.join(root, "igra2", "data-por", "USM00070027-data.txt.zip"),
          read(zpath)[:-40])  # a truncated archive
    orig["igra2"] = ig
    # ERA5 through the CDS API mock: the result of a pressure-levels job is
    # the sample's isobaric messages, of a single-levels job its surface ones
    pl, sl = b"", b""
    data = read(split)
    for off, length, fields in messages(split):
        f = fields[0]
        if f["typeOfLevel"] == "isobaricInhPa":
            pl += data[off:off + length]
        elif (f["shortName"], f["typeOfLevel"]) in {("sp", "surface"), ("orog", "surface"),
                                                    ("t", "surface"), ("2t", "heightAboveGround"),
                                                    ("10u", "heightAboveGround"),
                                                    ("10v", "heightAboveGround")}:
            sl += data[off:off + length]
    write(os.path.join(root, "cds-data", "reanalysis-era5-pressure-levels.grib"), pl)
    write(os.path.join(root, "cds-data", "reanalysis-era5-single-levels.grib"), sl)
    write(os.path.join(work, "era5-like.grib"), pl + sl)
    orig["era5"] = os.path.join(work, "era5-like.grib")
    return orig


# --------------------------------------------------------------------- server

class Handler(http.server.BaseHTTPRequestHandler):
    protocol_version = "HTTP/1.1"
    root = "."
    log_file = None
    rules = []
    lock = threading.Lock()

    def setup(self):
        super().setup()
        # headers and body go out in separate writes: without TCP_NODELAY
        # each response waits for the client's delayed ACK (~40 ms)
        self.connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def log_message(self, fmt, *args):  # quiet
        pass

    def record(self, **kw):
        kw.update(path=self.path, method=self.command, range=self.headers.get("Range"),
                  t=time.time())
        with self.lock:
            with open(self.log_file, "a") as f:
                f.write(json.dumps(kw) + "\n")

    def action(self):
        with self.lock:
            for r in self.rules:
                if re.search(r["path"], self.path):
                    if r["actions"] and r["actions"][0].startswith("always-"):
                        return r["actions"][0][len("always-"):]
                    if r["actions"]:
                        return r["actions"].pop(0)
        return None

    def simple(self, status, body=b"", headers=()):
        self.send_response(status)
        for k, v in headers:
            self.send_header(k, v)
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def do_HEAD(self):
        self.do_GET()

    def do_POST(self):
        cds_post(self)

    def do_GET(self):
        if self.path.startswith("/cds/api/"):
            return cds_get(self)
        act = self.action()
        if act and act.startswith("slow:"):
            time.sleep(float(act.split(":")[1]))
        path = os.path.normpath(os.path.join(self.root, self.path.split("?")[0].lstrip("/")))
        if self.path.split("?")[0].endswith("/cgi-bin/sounding"):
            # University of Wyoming: the page of the query's station and time,
            # or (as the real server does) a 200 page saying it cannot
            q = urllib.parse.parse_qs(urllib.parse.urlparse(self.path).query)
            frm = q["FROM"][0]
            name = (f"{q['STNM'][0]}_{q['YEAR'][0]}-{q['MONTH'][0]}-{frm[:2]}_{frm[2:]}Z.html")
            path = os.path.join(os.path.dirname(os.path.dirname(path)), name)
            if not os.path.isfile(path):
                self.record(status=200, action="cannot")
                return self.simple(200, b"<HTML>\n<TITLE>University of Wyoming - Radiosonde Data"
                                   b"</TITLE>\n<BODY>\nCan't get " + q["STNM"][0].encode() +
                                   b" Observations at " + frm[2:].encode() + b"Z.\n</BODY>"
                                   b"</HTML>\n", [("Content-Type", "text/html")])
        if not path.startswith(os.path.abspath(self.root)) or not os.path.isfile(path):
            self.record(status=404, action=act)
            return self.simple(404, b"not found\n")
        if act in ("500", "503"):
            self.record(status=int(act), action=act)
            return self.simple(int(act), b"server error\n")
        if act == "404":
            self.record(status=404, action=act)
            return self.simple(404, b"not found\n")
        if act and act.startswith("429:"):
            self.record(status=429, action=act)
            return self.simple(429, b"slow down\n", [("Retry-After", act.split(":")[1])])
        if act == "html":
            page = (b"<!DOCTYPE html><html><head><title>Service temporarily unavailable</title>"
                    b"</head><body>maintenance</body></html>\n")
            self.record(status=200, action=act)
            return self.simple(200, page, [("Content-Type", "text/html")])
        data = read(path)
        status, first, last = 200, 0, len(data) - 1
        rng = self.headers.get("Range")
        if rng:
            m = re.fullmatch(r"bytes=(\d+)-(\d*)", rng.strip())
            if not m:
                self.record(status=416, action=act)
                return self.simple(416)
            first = int(m.group(1))
            last = min(int(m.group(2)) if m.group(2) else len(data) - 1, len(data) - 1)
            if first > last:
                self.record(status=416, action=act)
                return self.simple(416, b"", [("Content-Range", f"bytes */{len(data)}")])
            status = 206
        body = data[first:last + 1]
        self.send_response(status)
        self.send_header("Accept-Ranges", "bytes")
        self.send_header("Content-Type", "application/octet-stream")
        if status == 206:
            self.send_header("Content-Range", f"bytes {first}-{last}/{len(data)}")
        claimed = len(body) + (1000 if act == "short" else 0)
        self.send_header("Content-Length", str(claimed))
        if act in ("drop", "short"):
            self.send_header("Connection", "close")
        self.end_headers()
        self.record(status=status, action=act, bytes=len(body))
        if self.command == "HEAD":
            return
        if act == "drop":
            self.wfile.write(body[:len(body) // 2])
            self.wfile.flush()
            self.connection.shutdown(socket.SHUT_RDWR)
            self.close_connection = True
            return
        self.wfile.write(body)
        if act == "short":
            self.wfile.flush()
            self.connection.shutdown(socket.SHUT_RDWR)
            self.close_connection = True


class CdsMock:
    """The Climate Data Store API flow (docs/fetch.md): POST
    .../retrieve/v1/processes/DATASET/execute with PRIVATE-TOKEN and
    {"inputs": ...} -> a job; GET .../retrieve/v1/jobs/ID -> accepted, then
    running, then successful (failed when the request's year is 1999); GET
    .../jobs/ID/results -> asset.value.href and file:size."""
    KEY = "test-key"
    jobs = {}


def cds_post(h):
    m = re.fullmatch(r"/cds/api/retrieve/v1/processes/([\w-]+)/execute", h.path)
    body = h.rfile.read(int(h.headers.get("Content-Length", "0")))
    if not m:
        h.record(status=404, body=body.decode(errors="replace"))
        return h.simple(404, b'{"title": "not found"}')
    if h.headers.get("PRIVATE-TOKEN") != CdsMock.KEY:
        h.record(status=401, body=body.decode(errors="replace"))
        return h.simple(401, b'{"title": "Authentication failed"}',
                        [("Content-Type", "application/json")])
    req = json.loads(body)
    jid = f"job-{len(CdsMock.jobs) + 1}"
    CdsMock.jobs[jid] = {"dataset": m.group(1), "polls": 0,
                         "fail": "1999" in req["inputs"].get("year", [])}
    h.record(status=201, body=req)
    return h.simple(201, json.dumps({"processID": m.group(1), "jobID": jid,
                                     "status": "accepted"}).encode(),
                    [("Content-Type", "application/json")])


def cds_get(h):
    m = re.fullmatch(r"/cds/api/retrieve/v1/jobs/([\w-]+)(/results)?", h.path)
    if h.headers.get("PRIVATE-TOKEN") != CdsMock.KEY:
        return h.simple(401, b'{"title": "Authentication failed"}')
    job = CdsMock.jobs.get(m.group(1)) if m else None
    if job is None:
        return h.simple(404, b'{"title": "job not found"}')
    if m.group(2):
        name = f"{job['dataset']}.grib"
        size = os.path.getsize(os.path.join(h.root, "cds-data", name))
        host = h.headers.get("Host")
        h.record(status=200)
        return h.simple(200, json.dumps({"asset": {"value": {
            "type": "application/x-grib", "href": f"http://{host}/cds-data/{name}",
            "file:size": size}}}).encode(), [("Content-Type", "application/json")])
    job["polls"] += 1
    status = "running" if job["polls"] == 1 else ("failed" if job["fail"] else "successful")
    reply = {"jobID": m.group(1), "status": status}
    if status == "failed":
        reply["metadata"] = {"results": {"message": "no data for 1999 in this mock"}}
    h.record(status=200, job_status=status)
    return h.simple(200, json.dumps(reply).encode(), [("Content-Type", "application/json")])


class Server(socketserver.ThreadingMixIn, http.server.HTTPServer):
    daemon_threads = True
    allow_reuse_address = True


def serve(root, port_file, log_file, faults_file, lifetime_s=300.0):
    Handler.root = os.path.abspath(root)
    Handler.log_file = log_file
    Handler.rules = []
    if faults_file and os.path.exists(faults_file):
        with open(faults_file) as f:
            Handler.rules = json.load(f)
    srv = Server(("127.0.0.1", 0), Handler)
    with open(port_file + ".tmp", "w") as f:
        f.write(str(srv.server_address[1]))
    os.replace(port_file + ".tmp", port_file)
    threading.Timer(lifetime_s, srv.shutdown).start()
    srv.serve_forever(poll_interval=0.2)


class Mirror:
    """A running server (context manager): .url, .requests(), .stop()."""

    def __init__(self, root, work, faults=None):
        self.work = work
        self.port_file = os.path.join(work, f"port-{time.time_ns()}")
        self.log = self.port_file + ".log"
        open(self.log, "w").close()
        faults_file = self.port_file + ".faults.json"
        with open(faults_file, "w") as f:
            json.dump(faults or [], f)
        self.proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), "serve", root,
                                      self.port_file, self.log, faults_file])
        for _ in range(200):  # at most 10 s
            if os.path.exists(self.port_file):
                break
            time.sleep(0.05)
        else:
            self.stop()
            raise RuntimeError("the mirror server did not start")
        self.url = "http://127.0.0.1:" + read(self.port_file).decode().strip()

    def requests(self):
        with open(self.log) as f:
            return [json.loads(line) for line in f if line.strip()]

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


if __name__ == "__main__":
    if len(sys.argv) == 6 and sys.argv[1] == "serve":
        serve(*sys.argv[2:6])
    elif len(sys.argv) == 4 and sys.argv[1] == "build":
        print(json.dumps(build(sys.argv[2], sys.argv[3])))
    else:
        sys.exit(__doc__)
