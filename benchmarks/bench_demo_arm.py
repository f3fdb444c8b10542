"""The demo's arm world as a page sees it: how soon an episode starts, frames per second, the episode's wall time.

    PYTHONPATH=src python3 benchmarks/bench_demo_arm.py                   # starts `nesyctl demo` itself
    PYTHONPATH=src python3 benchmarks/bench_demo_arm.py --url http://127.0.0.1:8765/ --seeds 11,1 --methods dl

For each seed and method, in order (the first is cold: the program adapter loads and the first arm env is made):
the preview's time (``GET /api/start?world=arm``), the time from the request to the ``start`` event, the frames
per second between the first and the last ``step`` event, the whole episode's wall time, the mean frame size and
the outcome. Then one DL-only episode in this process, timed per part of a step: physics and controller, the
camera's frame, its PNG.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlsplit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_demo import start_demo  # noqa: E402


def get_json(url: str, path: str) -> dict:
    import http.client

    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=600)
    try:
        connection.request("GET", path)
        return json.loads(connection.getresponse().read())
    finally:
        connection.close()


def timed_episode(url: str, payload: dict) -> dict:
    """POST one episode and time each event's arrival."""
    import http.client

    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=600)
    started = time.perf_counter()
    arrivals: list[tuple[str, float, dict]] = []
    try:
        connection.request("POST", "/api/episodes", body=json.dumps(payload).encode(),
                           headers={"Content-Type": "application/json"})
        name = "message"
        for raw in connection.getresponse():
            line = raw.decode().rstrip("\r\n")
            if line.startswith("event:"):
                name = line[6:].strip()
            elif line.startswith("data:"):
                arrivals.append((name, time.perf_counter() - started, json.loads(line[5:])))
    finally:
        connection.close()
    steps = [(at, data) for name, at, data in arrivals if name == "step"]
    span = steps[-1][0] - steps[0][0] if len(steps) > 1 else 0.0
    frames = [len(data["frame"]) for _, data in steps if data.get("frame")]
    return {"start_s": arrivals[0][1], "steps": len(steps), "fps": (len(steps) - 1) / span if span else 0.0,
            "wall_s": arrivals[-1][1], "frame_kb": sum(frames) / max(1, len(frames)) / 1024,
            "status": arrivals[-1][2].get("status", "")}


def step_costs(seed: int) -> dict:
    """One DL-only episode here: mean ms per step of physics and controller, of the frame, of its PNG."""
    from PIL import Image

    from nesyctl.arm.env import make_arm_env
    from nesyctl.arm.policies import make_arm_policy

    env, policy = make_arm_env(render_mode="rgb_array"), make_arm_policy("dl")
    try:
        observation, info = env.reset(seed=seed)
        policy.reset(info)
        env.render()  # the GL context is made on the first frame
        totals, steps = {"step_ms": 0.0, "frame_ms": 0.0, "png_ms": 0.0}, 0
        while True:
            clock = time.perf_counter()
            observation, _, terminated, truncated, _ = env.step(policy.act(observation))
            after_step = time.perf_counter()
            frame = env.render()
            after_frame = time.perf_counter()
            Image.fromarray(frame).save(io.BytesIO(), format="PNG")
            totals["step_ms"] += (after_step - clock) * 1000
            totals["frame_ms"] += (after_frame - after_step) * 1000
            totals["png_ms"] += (time.perf_counter() - after_frame) * 1000
            steps += 1
            if terminated or truncated:
                break
    finally:
        env.close()
    return {key: value / steps for key, value in totals.items()} | {"steps": steps}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", help="a running demo (default: start one)")
    parser.add_argument("--seeds", default="11,11,1", help="comma-separated seeds, in order (default 11,11,1)")
    parser.add_argument("--methods", default="dl,llm+dl", help="comma-separated methods (default dl,llm+dl)")
    args = parser.parse_args()
    process = None
    url = args.url
    if url is None:
        process, url = start_demo(4, Path(tempfile.mkdtemp()) / "demo.log")
    try:
        for method in args.methods.split(","):
            for seed in (int(text) for text in args.seeds.split(",")):
                clock = time.perf_counter()
                preview = get_json(url, f"/api/start?seed={seed}&world=arm")
                preview_ms = (time.perf_counter() - clock) * 1000
                result = timed_episode(url, {"instruction": preview["instruction"], "world": "arm",
                                             "method": method, "seed": seed})
                print(f"seed {seed} {method}: preview {preview_ms:.0f} ms, start event {result['start_s']:.2f} s, "
                      f"{result['steps']} steps at {result['fps']:.1f} frames/s, episode {result['wall_s']:.2f} s, "
                      f"frame {result['frame_kb']:.1f} KB: {result['status']}", flush=True)
    finally:
        if process is not None:
            process.terminate()
            process.wait(timeout=30)
    costs = step_costs(int(args.seeds.split(",")[0]))
    print(f"one step here ({costs['steps']} steps): physics and controller {costs['step_ms']:.1f} ms, "
          f"frame {costs['frame_ms']:.1f} ms, PNG {costs['png_ms']:.1f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
