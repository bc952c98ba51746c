"""Starts `sabat serve` on a free 127.0.0.1 port over a temporary data folder
(the shipped ensembles and the GFS sample copied in) for the serve tests."""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request


class Server:
    def __init__(self, binary, source, *extra):
        self.tmp = tempfile.mkdtemp(prefix="sabat-serve-")
        self.data = os.path.join(self.tmp, "data")
        os.makedirs(os.path.join(self.data, "weather"))
        shutil.copytree(os.path.join(source, "ensembles"), os.path.join(self.data, "ensembles"))
        shutil.copytree(os.path.join(source, "weather", "gfs"), os.path.join(self.data, "weather", "gfs"))
        shutil.copytree(os.path.join(source, "soundings", "ny-alesund"),
                        os.path.join(self.data, "soundings", "ny-alesund"))
        self.proc = subprocess.Popen([binary, "serve", "--port", "0", "--data", self.data, *extra],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        line = self.proc.stdout.readline()
        if "listening on http://127.0.0.1:" not in line:
            self.stop()
            sys.exit(f"sabat serve did not start: {line!r} {self.proc.stderr.read()!r}")
        self.url = line.split()[4].rstrip("/")
        self.port = int(self.url.rsplit(":", 1)[1])
        self.requested = set()  # (method, path without the query) of every request

    def request(self, path, method="GET", body=None, headers=None, timeout=60):
        """(status, headers, bytes) of a request; HTTP errors are returned, not raised."""
        self.requested.add((method, path.split("?")[0]))
        data = body if body is None or isinstance(body, bytes) else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, data=data, method=method, headers=headers or {})
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return r.status, r.headers, r.read()
        except urllib.error.HTTPError as e:
            return e.code, e.headers, e.read()

    def json(self, path, method="GET", body=None, expect=200):
        status, _, raw = self.request(path, method, body)
        doc = json.loads(raw)
        assert status == expect, f"{method} {path}: HTTP {status}, expected {expect}: {doc}"
        return doc

    def wait_run(self, run_id, timeout=120):
        t0 = time.time()
        while time.time() - t0 < timeout:
            j = self.json(f"/api/runs/{run_id}?wait=2")
            if j["state"] in ("done", "failed", "cancelled"):
                return j
        raise AssertionError(f"run {run_id} did not end in {timeout} s")

    def alive(self):
        return self.proc.poll() is None

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
        shutil.rmtree(self.tmp, ignore_errors=True)
