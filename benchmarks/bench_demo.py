"""The demo server under load: N concurrent episode requests, then the page's size.

    PYTHONPATH=src python3 benchmarks/bench_demo.py                       # starts `nesyctl demo` itself
    PYTHONPATH=src python3 benchmarks/bench_demo.py --url http://127.0.0.1:8765/ --requests 50 --retry

All N requests are released at once (a barrier), each reads its event stream to the end. Prints how many
completed (an `end` event), were refused as busy (HTTP 503 "busy, try again"), ended with a `failure` event,
and errors (anything else: a 5xx, a broken stream, an exception; the target is 0); the median time to the
first event and to the end of the completed episodes; with ``--retry``, refused clients try again after the
server's Retry-After until every episode has run; and the page's size in KB (HTML + JS + CSS).
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit

READY = re.compile(r"open (http://[^/\s]+/)")
PAGE_FILES = ("/", "/static/app.js", "/static/style.css")
INSTRUCTIONS = ("put the red marker under the blue one", "move the red marker above the blue one",
                "red goes east of blue", "put red to the left of the blue marker")


def start_demo(max_episodes: int, log: Path) -> tuple[subprocess.Popen, str]:
    command = [sys.executable, "-m", "nesyctl", "demo", "--port", "0", "--max-episodes", str(max_episodes)]
    with log.open("wb") as handle:
        process = subprocess.Popen(command, stdout=handle, stderr=subprocess.STDOUT, env=dict(os.environ))
    while not (found := READY.search(log.read_text(errors="replace"))):
        if process.poll() is not None:
            sys.exit(f"nesyctl demo exited: {log.read_text()[-1000:]}")
        time.sleep(0.2)
    return process, found.group(1)


def episode(url: str, payload: dict, retry: bool) -> dict:
    """One client: POST, read the stream; with ``retry``, try again after a 503 until admitted."""
    parts = urlsplit(url)
    started, attempts = time.perf_counter(), 0
    while True:
        attempts += 1
        connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=600)
        try:
            connection.request("POST", "/api/episodes", body=json.dumps(payload).encode(),
                               headers={"Content-Type": "application/json"})
            response = connection.getresponse()
            if response.status == 503 and b"busy, try again" in (body := response.read()):
                if not retry:
                    return {"kind": "busy", "attempts": attempts}
                time.sleep(float(response.getheader("Retry-After", "1")))
                continue
            if response.status != 200:
                return {"kind": "error", "detail": f"HTTP {response.status} {body[:200]!r}"}
            first, last = None, None
            for raw in response:
                if raw.startswith(b"event:"):
                    first = first or time.perf_counter()
                    last = raw[6:].strip().decode()
            kind = {"end": "completed", "failure": "failed"}.get(last, "error")
            return {"kind": kind, "attempts": attempts, "first_s": (first or started) - started,
                    "total_s": time.perf_counter() - started, "detail": f"last event {last!r}"}
        except (OSError, http.client.HTTPException) as error:
            return {"kind": "error", "detail": f"{type(error).__name__}: {error}"}
        finally:
            connection.close()


def page_size_kb(url: str) -> float:
    parts = urlsplit(url)
    total = 0
    for path in PAGE_FILES:
        connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=30)
        connection.request("GET", path)
        total += len(connection.getresponse().read())
        connection.close()
    return total / 1024


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default=None, help="a running demo (default: start one)")
    parser.add_argument("--requests", type=int, default=50)
    parser.add_argument("--max-episodes", type=int, default=8, help="the bound of the demo this script starts")
    parser.add_argument("--method", default="llm+dl", choices=("llm+dl", "llm", "dl"))
    parser.add_argument("--retry", action="store_true", help="refused clients retry until their episode ran")
    args = parser.parse_args()
    process = None
    url = args.url
    if url is None:
        log = Path(tempfile.mkdtemp(prefix="bench_demo_")) / "demo.log"
        process, url = start_demo(args.max_episodes, log)
        print(f"started nesyctl demo at {url} (--max-episodes {args.max_episodes}; log {log})")
    try:
        barrier, results = threading.Barrier(args.requests), [None] * args.requests

        def client(index: int) -> None:
            payload = {"instruction": INSTRUCTIONS[index % len(INSTRUCTIONS)], "method": args.method,
                       "seed": index}
            barrier.wait()
            results[index] = episode(url, payload, args.retry)

        threads = [threading.Thread(target=client, args=(index,)) for index in range(args.requests)]
        started = time.perf_counter()
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join()
        wall = time.perf_counter() - started
        kinds = {kind: sum(1 for r in results if r["kind"] == kind) for kind in ("completed", "busy", "failed",
                                                                                 "error")}
        done = [r for r in results if r["kind"] == "completed"]
        print(f"{args.requests} concurrent requests ({args.method}{', retrying' if args.retry else ''}): "
              f"completed {kinds['completed']}, refused as busy {kinds['busy']}, failed {kinds['failed']}, "
              f"errors {kinds['error']}; wall {wall:.1f} s")
        if done:
            print(f"completed episodes: first event median {statistics.median(r['first_s'] for r in done):.2f} s, "
                  f"end median {statistics.median(r['total_s'] for r in done):.2f} s, "
                  f"max {max(r['total_s'] for r in done):.2f} s; refused attempts before admission "
                  f"{sum(r['attempts'] - 1 for r in done)} (at most {max(r['attempts'] for r in done) - 1} "
                  "for one client)")
        for r in results:
            if r["kind"] == "error":
                print(f"error: {r['detail']}")
        print(f"page size: {page_size_kb(url):.1f} KB (HTML + JS + CSS)")
    finally:
        if process is not None:
            process.terminate()
            process.wait(timeout=10)


if __name__ == "__main__":
    main()
