#!/usr/bin/env python3
"""Latency and throughput of the render service (stdlib only), per backend.

Renders 5IY4 (uploaded as inline text, fitted) at each size, each request
with a slightly different viewport so the PNG cache never answers, and
reports the median latency; then the throughput at a given concurrency.

By default it starts the service itself once per --configs entry (the
release binary, the bundled models), so the execution providers, precisions
and worker x thread splits are measured in one run, side by side, with the
ratio to the first entry; the services run at once and take turns, request
by request, so that a slow spell of a shared machine falls on all alike.
Configs with different EPs disturb each other that way on a small VM: an
OpenVINO bf16 render at 512² took 38 ms alone or beside another OpenVINO
service, and 60-77 ms between the renders of a CPU-EP service (even with
that service's process stopped while the OpenVINO one rendered), so
--sequential measures one service after another, each alone; use it to
compare EPs:

    scripts/bench_service.py --style chalk \\
        --configs cpu-f32,openvino-bf16,openvino-bf16:w2:t1

A config is EP-PRECISION[:wWORKERS][:tTHREADS][:mMODELS] (workers: renders
at once; threads: intra-op threads per inference, 0 = the service's default;
models: a models folder other than the bundled one, to compare two exports;
relative to the repository root, without ':' or ',').
--url measures one service that is already running instead.
"""
import argparse
import concurrent.futures as cf
import itertools
import json
import os
import pathlib
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = pathlib.Path(__file__).resolve().parent.parent
EXAMPLE = ROOT.parent / "shared" / "structures" / "examples" / "5iy4.pdb"
BIN = ROOT / "target" / "release" / "prot2prot"
counter = itertools.count(1)


def render(url: str, text: str, style: str, size: int) -> float:
    body = json.dumps({
        "structure": text, "style": style, "size": size,
        "viewport": {"euler": {"x": next(counter) * 0.01}, "fit": True},
    }).encode()
    req = urllib.request.Request(url + "/v1/render", data=body, headers={"content-type": "application/json"})
    t = time.perf_counter()
    with urllib.request.urlopen(req, timeout=120) as r:
        r.read()
        assert r.status == 200 and r.headers["x-cache"] == "miss"
    return time.perf_counter() - t


def measure(urls: dict[str, str], a, text: str) -> dict[str, dict]:
    """Medians per service; the services take turns request by request, so a slow
    spell of a shared machine falls on every one of them alike."""
    for url in urls.values():
        render(url, text, a.style, 256)  # first request: connection, caches
    out = {n: {} for n in urls}
    for size in a.sizes:
        times = {n: [] for n in urls}
        for _ in range(a.repeats):
            for n, url in urls.items():
                times[n].append(render(url, text, a.style, size))
        for n in urls:
            out[n][f"latency {size}² (ms)"] = statistics.median(times[n]) * 1e3
    # Throughput: half the requests in the given order of services, half in reverse.
    half = max(a.requests // 2, 1)
    spent = dict.fromkeys(urls, 0.0)
    for order in (list(urls), list(reversed(urls))):
        for n in order:
            t = time.perf_counter()
            with cf.ThreadPoolExecutor(a.concurrency) as pool:
                list(pool.map(lambda _: render(urls[n], text, a.style, a.throughput_size), range(half)))
            spent[n] += time.perf_counter() - t
    for n in urls:
        out[n][f"throughput c={a.concurrency} {a.throughput_size}² (renders/s)"] = 2 * half / spent[n]
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start(config: str) -> tuple[subprocess.Popen, str]:
    parts = config.split(":")
    ep, precision = parts[0].split("-")
    args = [str(BIN), "serve", "--ep", ep, "--precision", precision]
    for p in parts[1:]:
        flag = {"w": "--render-workers", "t": "--threads", "m": "--models"}[p[0]]
        args += [flag, p[1:]]
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    env = dict(os.environ, PROT2PROT_BIND=f"127.0.0.1:{port}", PROT2PROT_LOG="warn")
    # A file, not a pipe: services run for the whole measurement and a full pipe would block one.
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=log)
    deadline = time.time() + 120
    while time.time() < deadline:
        if proc.poll() is not None:
            log.seek(0)
            raise SystemExit(f"{config}: service exited {proc.returncode}: {log.read().decode()[-2000:]}")
        try:
            with urllib.request.urlopen(url + "/readyz", timeout=2) as r:
                ready = json.load(r)
            served = {(m["ep"], m["precision"]) for m in ready["models"]}
            if served != {(ep, precision)}:
                proc.kill()
                raise SystemExit(f"{config}: the service serves {served}, not {ep}-{precision}")
            return proc, url
        except (OSError, ValueError):
            time.sleep(0.3)
    proc.kill()
    raise SystemExit(f"{config}: not ready within 120 s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--url", help="measure this running service instead of starting one per config")
    ap.add_argument("--configs", default="cpu-f32,openvino-bf16")
    ap.add_argument("--style", default="chalk")
    ap.add_argument("--sizes", default="256,512,1024")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--concurrency", type=int, default=4)
    ap.add_argument("--requests", type=int, default=40)
    ap.add_argument("--throughput-size", type=int, default=512)
    ap.add_argument("--sequential", action="store_true",
                    help="run and measure the configs one after another, each alone (compare EPs so)")
    a = ap.parse_args()
    a.sizes = [int(s) for s in a.sizes.split(",")]
    text = EXAMPLE.read_text()
    if a.url:
        results = measure({a.url: a.url}, a, text)
    else:
        if not BIN.is_file():
            raise SystemExit(f"{BIN} missing: run `make build`")
        configs = list(dict.fromkeys(a.configs.split(",")))
        groups = [[c] for c in configs] if a.sequential else [configs]
        results = {}
        for group in groups:
            procs, urls = [], {}
            try:
                for config in group:  # a group runs at once, measured in turns
                    proc, urls[config] = start(config)
                    procs.append(proc)
                results |= measure(urls, a, text)
            finally:
                for proc in procs:
                    proc.terminate()
                    proc.wait(timeout=30)
    names = list(results)
    rows = list(results[names[0]])
    width = max(len(r) for r in rows)
    order = "one after another" if a.sequential and not a.url else "in turns"
    print(f"5IY4 fitted, style {a.style}, medians of {a.repeats}; throughput over {a.requests} requests; "
          f"services measured {order}")
    print(f"| {'':<{width}} | " + " | ".join(names) + " |")
    print(f"|{'-' * (width + 2)}|" + "|".join("-" * (len(n) + 2) for n in names) + "|")
    for r in rows:
        base = results[names[0]][r]
        cells = []
        for n in names:
            v = results[n][r]
            ratio = (base / v if "latency" in r else v / base) if n != names[0] else None
            cells.append(f"{v:.1f}" + (f" ({ratio:.1f}×)" if ratio else ""))
        print(f"| {r:<{width}} | " + " | ".join(c.ljust(len(n)) for c, n in zip(cells, names)) + " |")


if __name__ == "__main__":
    main()
