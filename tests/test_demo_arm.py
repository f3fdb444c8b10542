"""The demo's arm world through its HTTP API, in process (Starlette's TestClient) against a real MuJoCo arm env and
the real default model: the start preview is the env's table and its camera frame, an episode streams `start`, one
`step` per control step with the camera's frame and the step's info, then `end`, exactly as `run_arm_episode`
plays the same table and program here; an instruction the model refuses moves nothing and says why; bad requests
are one line and a 4xx; the other worlds' episodes do not wait while the arm's thread is busy."""

from __future__ import annotations

import base64
import io
import json
import re
import threading
from collections.abc import Iterator

import numpy as np
import pytest
from PIL import Image
from starlette.testclient import TestClient

from nesyctl.arm.env import RENDER_SIZE, make_arm_env
from nesyctl.arm.language import instruction as phrase
from nesyctl.arm.policies import make_arm_policy
from nesyctl.arm.rollout import run_arm_episode
from nesyctl.demo import DemoConfig, DemoService, create_app
from nesyctl.demo.protocol import MAX_INSTRUCTION_CHARS, MAX_SEED
from nesyctl.demo.worker import ARM_LANE

pytestmark = pytest.mark.slow  # a real model and a real MuJoCo env

SEED = 11  # a pair task: "Move the green moon above the yellow moon", 29 control steps for the arm controller
FRAME = re.compile(r"data:image/png;base64,(.+)")


@pytest.fixture(scope="module")
def service() -> DemoService:
    return DemoService(DemoConfig(max_episodes=2))


@pytest.fixture(scope="module")
def client(service: DemoService) -> Iterator[TestClient]:
    with TestClient(create_app(service), base_url="http://127.0.0.1") as test_client:
        yield test_client


def decoded(frame: str) -> Image.Image:
    match = FRAME.fullmatch(frame)
    assert match, frame[:40]
    image = Image.open(io.BytesIO(base64.b64decode(match.group(1))))
    image.load()
    return image


def episode(client: TestClient, payload: dict) -> list[tuple[str, dict]]:
    """The events of one episode over the API (the stream read to its end)."""
    events, name = [], "message"
    with client.stream("POST", "/api/episodes", json=payload) as response:
        assert response.status_code == 200, response.read()
        assert response.headers["content-type"].startswith("text/event-stream")
        for line in response.iter_lines():
            if line.startswith("event:"):
                name = line[6:].strip()
            elif line.startswith("data:"):
                events.append((name, json.loads(line[5:])))
    return events


def test_the_preview_is_the_envs_table_and_its_camera_frame(client):
    preview = client.get(f"/api/start?seed={SEED}&world=arm").json()
    env = make_arm_env(render_mode="rgb_array")
    try:
        _, info = env.reset(seed=SEED)
        table = env.unwrapped
        assert preview["world"] == "arm" and preview["family"] == info["family"] == "pair"
        assert preview["instruction"] == phrase(table.scene, table.program, seed=SEED) == (
            "Move the green moon above the yellow moon")
        assert preview["relation"] == table.program.compact() and preview["horizon"] == 100
        assert [o["id"] for o in preview["objects"]] == [o["id"] for o in info["objects"]]
        assert np.allclose([[o["x"], o["y"]] for o in preview["objects"]], info["board_positions"])
        image = decoded(preview["frame"])
        assert image.size == (RENDER_SIZE, RENDER_SIZE) and image.mode == "RGB"
        assert np.array_equal(np.asarray(image), env.render())  # the env's own camera frame, unchanged
    finally:
        env.close()


def test_a_dl_episode_streams_every_frame_and_the_steps_info(client):
    preview = client.get(f"/api/start?seed={SEED}&world=arm").json()
    stream = episode(client, {"instruction": preview["instruction"], "world": "arm", "method": "dl", "seed": SEED})
    names = [name for name, _ in stream]
    assert names[0] == "start" and names[-1] == "end" and set(names[1:-1]) == {"step"}, names
    start, steps, end = stream[0][1], [data for name, data in stream if name == "step"], stream[-1][1]
    assert start["goal"]["relation"] == preview["relation"]  # the model read the program the table was drawn for
    assert start["objects"] == preview["objects"] and start["completed"] == [False] and start["step"] == 0

    env = make_arm_env()  # the same table and program, played here with the CLI's objects
    try:
        record = run_arm_episode(env, make_arm_policy("dl"), seed=SEED)
    finally:
        env.close()
    assert [s["step"] for s in steps] == list(range(1, record.steps + 1))
    for step, positions in zip(steps, record.positions[1:], strict=True):
        assert np.allclose([[o["x"], o["y"]] for o in step["objects"]], positions, atol=0.01)
        assert decoded(step["frame"]).size == (RENDER_SIZE, RENDER_SIZE)
        assert set(step) >= {"completed", "partial_credit", "displaced", "fallen", "failure", "held", "success"}
    assert len({s["frame"] for s in steps}) > len(steps) // 2  # the arm moves in the frames
    assert any(s["held"] == "green_moon" for s in steps)  # the hand carried the mover
    last = steps[-1]
    assert last["success"] is record.success is True and last["completed"] == [True] and last["done"] is True
    assert last["displaced"] == record.displaced == [] and last["fallen"] == [] and last["failure"] is None
    assert all(s["success"] is False and s["done"] is False for s in steps[:-1])
    assert end == {"status": f"success in {record.steps} steps (optimal {record.optimal_steps})", "success": True,
                   "steps": record.steps, "optimal_steps": record.optimal_steps} and end["status"] == last["status"]
    health = client.get("/api/health").json()
    assert health["active_episodes"] == 0 and health["failed"] == 0


def test_an_instruction_the_model_refuses_moves_nothing_and_says_why(client):
    before = client.get("/api/health").json()
    stream = episode(client, {"instruction": "put the purple pyramid in the top left", "world": "arm",
                              "method": "dl", "seed": SEED})
    assert [name for name, _ in stream] == ["start", "end"]
    start, end = stream[0][1], stream[-1][1]
    assert start["goal"]["relation"] == "none" and start["status"].startswith("nothing moved: ")
    assert end["status"] == start["status"] and end["steps"] == 0 and end["success"] is False
    assert client.get("/api/health").json()["steps"] == before["steps"]


@pytest.mark.parametrize(("method", "path", "body", "status", "words"), [
    ("GET", "/api/start?world=moon&seed=1", None, 422, "unknown world"),
    ("GET", "/api/start?world=arm&seed=-1", None, 422, "seed must be a whole number"),
    ("GET", f"/api/start?world=arm&seed={MAX_SEED + 1}", None, 422, f"from 0 to {MAX_SEED}"),
    ("POST", "/api/episodes", {"instruction": "x", "world": "moon"}, 422, "unknown world"),
    ("POST", "/api/episodes", {"instruction": "x", "world": "arm", "method": "teleport"}, 422, "unknown method"),
    ("POST", "/api/episodes", {"instruction": "x", "world": "arm", "seed": "one"}, 422, "seed"),
    ("POST", "/api/episodes", {"instruction": "x", "world": "arm", "seed": -3}, 422, "seed"),
    ("POST", "/api/episodes", {"instruction": "a" * 1000, "world": "arm"}, 422, f"at most {MAX_INSTRUCTION_CHARS}"),
    ("POST", "/api/episodes", {"instruction": "x", "world": "arm", "model": "gguf:/etc/passwd"}, 422, "not served"),
])
def test_a_bad_arm_request_gets_one_line_and_a_4xx(client, method, path, body, status, words):
    response = client.request(method, path, json=body)
    assert response.status_code == status, response.text
    message = response.json()["error"]
    assert words in message and "\n" not in message
    assert client.get("/api/health").json()["active_episodes"] == 0


def test_the_other_worlds_do_not_wait_while_the_arm_lane_is_busy(client, service):
    """Every arm env job runs on the arm lane; with that lane held by a job that waits for this test, a relation
    and a scene episode still play to their end, and the arm's preview comes once the lane is free."""
    release, preview = threading.Event(), {}
    service.worker.call_later(ARM_LANE, release.wait)  # the arm lane is busy until release is set
    waiting = threading.Thread(target=lambda: preview.update(client.get("/api/start?seed=1&world=arm").json()))
    waiting.start()
    try:
        relation = episode(client, {"instruction": "put the red marker under the blue one", "method": "dl", "seed": 3})
        scene = client.get("/api/start?seed=4&world=scene").json()
        scene_stream = episode(client, {"instruction": scene["instruction"], "world": "scene", "method": "dl",
                                        "seed": 4})
        assert relation[-1][0] == "end" and relation[-1][1]["success"] is True
        assert scene_stream[-1][0] == "end" and scene_stream[-1][1]["success"] is True
        assert not preview and waiting.is_alive()  # the arm's preview is still queued behind the busy job
    finally:
        release.set()
        waiting.join(timeout=120)
    assert preview["world"] == "arm" and preview["seed"] == 1
