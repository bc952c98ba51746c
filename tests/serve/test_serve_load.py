"""A bounded load test of `sabat serve` on 127.0.0.1: 200 Tawhiri
predictions (standard profile through the GFS sample) sent at once from 200
client threads; every answer must be a complete prediction, the server
must keep answering, and the latency percentiles are printed (docs/serve.md
quotes them).

usage: test_serve_load.py SABAT_BINARY SOURCE_DIR"""
import json
import os
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from serve_helper import Server  # noqa: E402

N = 200
binary, source = sys.argv[1], sys.argv[2]
s = Server(binary, source)
ok = True
try:
    # Warm up: the first prediction loads the GFS grid (about 1 s).
    s.json("/api/v1/?launch_latitude=78.9&launch_longitude=11.9&launch_datetime=2011-01-15T12:00:00Z"
           "&ascent_rate=5&burst_altitude=30000&descent_rate=5")
    barrier = threading.Barrier(N)
    results = [None] * N

    def client(i):
        # Launch sites spread over Svalbard and the Barents Sea, rates varied.
        q = (f"launch_latitude={76 + (i % 40) * 0.1:.2f}&launch_longitude={5 + (i % 50) * 0.5:.1f}"
             f"&launch_datetime=2011-01-15T{10 + i % 4:02d}:00:00Z&ascent_rate={4 + i % 3}"
             f"&burst_altitude={25000 + 100 * (i % 50)}&descent_rate={4 + i % 5}")
        barrier.wait()
        t0 = time.perf_counter()
        try:
            status, _, raw = s.request("/api/v1/?" + q, timeout=120)
            doc = json.loads(raw)
            good = status == 200 and [p["stage"] for p in doc["prediction"]] == ["ascent", "descent"]
        except Exception as e:  # noqa: BLE001
            good, status = False, repr(e)
        results[i] = (time.perf_counter() - t0, good, status)

    threads = [threading.Thread(target=client, args=(i,)) for i in range(N)]
    t_all = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join(180)
    wall = time.perf_counter() - t_all
    bad = [r for r in results if r is None or not r[1]]
    if bad:
        ok = False
        print(f"FAIL: {len(bad)} of {N} requests failed: {bad[:5]}")
    lat = sorted(r[0] for r in results if r)

    def pct(p):
        return lat[min(len(lat) - 1, int(round(p / 100 * (len(lat) - 1))))]

    print(f"{N} concurrent Tawhiri predictions in {wall:.2f} s ({N / wall:.0f} requests/s): latency "
          f"p50 {pct(50) * 1000:.0f} ms, p90 {pct(90) * 1000:.0f} ms, p99 {pct(99) * 1000:.0f} ms, "
          f"max {lat[-1] * 1000:.0f} ms")
    if not (s.alive() and s.json("/api/health")["status"] == "ok"):
        ok = False
        print("FAIL: the server does not answer after the load")
finally:
    s.stop()
sys.exit(0 if ok else 1)
