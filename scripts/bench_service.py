#!/usr/bin/env python3
"""Latency and throughput of a running render service (stdlib only).

Renders 5IY4 (uploaded as inline text) at each size, each request with a
slightly different viewport so the PNG cache never answers, and prints the
median latency; then the throughput at a given concurrency.

usage: scripts/bench_service.py --url http://127.0.0.1:8080 --style chalk
       [--sizes 256,512,1024] [--repeats 7] [--concurrency 4] [--requests 16]
"""
import argparse
import concurrent.futures as cf
import json
import pathlib
import statistics
import time
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLE = ROOT.parent / "shared" / "structures" / "examples" / "5iy4.pdb"
counter = 0


def render(url: str, text: str, style: str, size: int) -> float:
    global counter
    counter += 1
    body = json.dumps({
        "structure": text, "style": style, "size": size,
        "viewport": {"euler": {"x": counter * 0.01}, "fit": True},
    }).encode()
    req = urllib.request.Request(url + "/v1/render", data=body,
                                 headers={"content-type": "application/json"})
    t = time.perf_counter()
    with urllib.request.urlopen(req, timeout=120) as r:
        r.read()
        assert r.status == 200 and r.headers["x-cache"] == "miss"
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", default="http://127.0.0.1:8080")
    ap.add_argument("--style", required=True)
    ap.add_argument("--sizes", default="256,512,1024")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--concurrency", type=int, default=4)
    ap.add_argument("--requests", type=int, default=16)
    ap.add_argument("--throughput-size", type=int, default=512)
    a = ap.parse_args()
    text = EXAMPLE.read_text()
    render(a.url, text, a.style, 256)  # warm-up
    for size in map(int, a.sizes.split(",")):
        times = [render(a.url, text, a.style, size) for _ in range(a.repeats)]
        print(f"latency {size}x{size}: median {statistics.median(times) * 1e3:.0f} ms "
              f"(min {min(times) * 1e3:.0f}, max {max(times) * 1e3:.0f}, n={len(times)})")
    t = time.perf_counter()
    with cf.ThreadPoolExecutor(a.concurrency) as pool:
        lat = list(pool.map(lambda _: render(a.url, text, a.style, a.throughput_size),
                            range(a.requests)))
    wall = time.perf_counter() - t
    print(f"throughput at concurrency {a.concurrency}, {a.throughput_size}x{a.throughput_size}: "
          f"{a.requests / wall:.2f} renders/s ({a.requests} in {wall:.1f} s; "
          f"median latency {statistics.median(lat) * 1e3:.0f} ms)")


if __name__ == "__main__":
    main()
