#!/usr/bin/env python3
"""Soak test of the service on loopback: N minutes at concurrency C with a
mix of valid renders (random views, 256² and 512²), invalid inputs,
oversized bodies and slow clients (header lines trickled, as slowloris, and
a body sent at 1 byte/s). Reports: 5xx other than 503 backpressure (must be
0), resident memory after warm-up and at the end (growth must stay < 10%),
and p50/p99 latency of the valid renders. Starts its own service (bundled
models, short read timeouts so slow clients are cut off within the run).

    .venv/bin/python scripts/soak.py --minutes 10 --concurrency 8
"""

import argparse
import json
import random
import socket
import statistics
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests/web"))
from harness import EXAMPLE, Service_  # noqa: E402

PDB = EXAMPLE.read_bytes()


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def post(base, path, body: bytes, ctype="application/json", timeout=120):
    req = urllib.request.Request(base + path, data=body, headers={"Content-Type": ctype})
    t = time.perf_counter()
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            r.read()
            return r.status, time.perf_counter() - t
    except urllib.error.HTTPError as e:
        e.read()
        return e.code, time.perf_counter() - t


def valid(base):
    v = {"euler": {"x": random.uniform(-180, 180), "y": random.uniform(-180, 180)}, "fit": True}
    body = json.dumps({"structure": PDB.decode(), "size": random.choice([256, 512]),
                       "style": random.choice(["simple_surf", "chalk", "chalk_shadow"]), "viewport": v})
    return "valid", *post(base, "/v1/render", body.encode())


INVALID = [
    b'{"structure": "ATOM garbage", "size": 512}',
    b'{"pdb_id": "../../etc/passwd"}',
    b'{"structure": "x", "viewport": {"rotation": [[2,0,0],[0,1,0],[0,0,1]]}}',
    b'{"structure": "x", "size": -4}',
    b'not json at all',
    b'{"pdb_id": "5IY4", "structure": "both"}',
    b'{"structure": "HETATM    1  C   LIG A   1     nan nan nan  1.00  0.00           C\\n"}',
]


def invalid(base):
    return "invalid", *post(base, "/v1/render", random.choice(INVALID))


def raw(base, head: bytes, trickle: bytes = b"", limit_s: float = 60):
    """Sends `head`, then `trickle` once a second (a slow client), until the
    service answers or closes; returns (status or 0, seconds)."""
    host, port = base.removeprefix("http://").split(":")
    t = time.perf_counter()
    s = socket.create_connection((host, int(port)))
    s.settimeout(1)
    answer = b""
    try:
        s.sendall(head)
        while time.perf_counter() - t < limit_s and b"\r\n\r\n" not in answer:
            if trickle:
                s.sendall(trickle)
            try:
                chunk = s.recv(4096)
                if not chunk:
                    break
                answer += chunk
            except socket.timeout:
                pass
    except OSError:
        pass
    s.close()
    status = int(answer.split(b" ")[1]) if answer.startswith(b"HTTP/1.1 ") else 0
    return status, time.perf_counter() - t


def oversized(base):
    # A declared body over --max-body-bytes (8 MiB below): 413 before the body is read.
    return "oversized", *raw(base, b"POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                             b"Content-Length: %d\r\n\r\n{" % (9 << 20))


def slow_headers(base):
    # Slowloris: header lines trickled; the header read timeout closes it (status 0).
    return "slow_headers", *raw(base, b"GET /healthz HTTP/1.1\r\nHost: x\r\n", b"X-Slow: 1\r\n")


def slow_body(base):
    # A body at 1 byte/s: 408 after the body read timeout.
    return "slow_body", *raw(base, b"POST /v1/render HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                             b"Content-Length: 100000\r\n\r\n", b" ")


MIX = [(valid, 60), (invalid, 20), (oversized, 5), (slow_headers, 5), (slow_body, 5)]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--minutes", type=float, default=10)
    ap.add_argument("--concurrency", type=int, default=8)
    ap.add_argument("--warmup-s", type=float, default=30)
    # The PNG cache is bounded (--cache-bytes) and fills during a soak of
    # distinct views; off by default so that memory growth measures leaks.
    ap.add_argument("--cache-bytes", type=int, default=0)
    a = ap.parse_args()
    random.seed(1)
    svc = Service_("--max-body-bytes", str(8 << 20), "--cache-bytes", str(a.cache_bytes), "--header-read-timeout-ms", "5000",
                   "--body-read-timeout-ms", "10000", "--queue", "16")
    pid = svc.proc.pid
    results = []
    lock = threading.Lock()
    end = time.time() + a.minutes * 60
    rss = {"start": rss_kib(pid)}

    def worker():
        fns = [f for f, w in MIX for _ in range(w)]
        while time.time() < end:
            try:
                r = random.choice(fns)(svc.base)
            except Exception as e:  # a client-side failure is a finding too
                r = ("client_error:" + type(e).__name__, -1, 0.0)
            with lock:
                results.append((time.time(),) + r)

    def sampler():
        t0 = time.time()
        while time.time() < end:
            time.sleep(5)
            if "warm" not in rss and time.time() - t0 > a.warmup_s:
                rss["warm"] = rss_kib(pid)
            rss["peak"] = max(rss.get("peak", 0), rss_kib(pid))

    threads = [threading.Thread(target=sampler)]
    with ThreadPoolExecutor(a.concurrency) as ex:
        for _ in range(a.concurrency):
            ex.submit(worker)
        threads[0].start()
    threads[0].join()
    rss["end"] = rss_kib(pid)
    svc.stop()

    by_kind = {}
    for _, kind, status, secs in results:
        by_kind.setdefault(kind, []).append((status, secs))
    bad = [(k, s) for _, k, s, _ in results if s >= 500 and s != 503]
    print(f"{len(results)} requests in {a.minutes} min at concurrency {a.concurrency}")
    for kind, rs in sorted(by_kind.items()):
        codes = {}
        for s, _ in rs:
            codes[s] = codes.get(s, 0) + 1
        print(f"  {kind:<14} {len(rs):>6}  statuses {dict(sorted(codes.items()))}")
    lat = sorted(secs for s, secs in by_kind.get("valid", []) if s == 200)
    if lat:
        p = lambda q: lat[min(len(lat) - 1, int(q * len(lat)))]  # noqa: E731
        print(f"valid renders: {len(lat)} ok, p50 {p(0.5) * 1e3:.0f} ms, p99 {p(0.99) * 1e3:.0f} ms, max {lat[-1] * 1e3:.0f} ms")
    growth = (rss["end"] - rss["warm"]) / rss["warm"] * 100 if rss.get("warm") else float("nan")
    print(f"RSS: start {rss['start'] / 1024:.0f} MiB, after warm-up {rss.get('warm', 0) / 1024:.0f} MiB, "
          f"peak {rss.get('peak', 0) / 1024:.0f} MiB, end {rss['end'] / 1024:.0f} MiB ({growth:+.1f}% after warm-up)")
    print(f"5xx other than 503: {len(bad)} {bad[:5]}")
    ok = not bad and growth < 10 and not any(k.startswith("client_error") for k in by_kind)
    print("PASS" if ok else "FAIL")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
