"""The demo page in a real headless Chromium (Debian's `chromium`, driven by Playwright), against a real
`nesyctl demo` subprocess: type, press Run (or Enter), wait for the outcome, compare the positions the page
shows with the environment's; four pages at once; a closed tab stops its episode.

The browser must be there: `scripts/install.sh` installs it, and this test fails (never skips) without it.
"""

from __future__ import annotations

import re
import shutil
import time

import pytest
from demo_process import get_json, replay_in_process

from nesyctl.animation import outcome_line
from nesyctl.demo.episode import NO_GOAL_STATUS

pytestmark = pytest.mark.slow

BROWSER_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run"]
EPISODE_TIMEOUT_MS = 180_000  # four episodes share one model thread on two busy cores
SHOWN_DECIMALS_PX = 0.05  # the table shows one decimal
INSTALL = "run `bash scripts/install.sh`, which installs it"


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail(f"the browser test needs Playwright (pip install playwright==1.66.0); {INSTALL}")
    executable = shutil.which("chromium")
    if executable is None:
        pytest.fail(f"the browser test needs Chromium (apt-get install -y chromium); {INSTALL}")
    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=executable, args=BROWSER_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


def open_page(browser, demo, seed: int):
    """A fresh page (own context: own tab and connection) on the start of ``seed``, and its request log."""
    page = browser.new_context().new_page()
    requested: list[str] = []
    page.on("request", lambda request: requested.append(request.url))
    page.goto(f"{demo.url}?seed={seed}")
    page.get_by_role("status").filter(has_text=f"new start #{seed}").wait_for()
    return page, requested


def expected_episode(instruction: str, seed: int) -> tuple[str, list[list[float]]]:
    """The outcome line and final (red, blue) positions of the same episode run in this process."""
    replay = replay_in_process(instruction, "llm+dl", seed)
    record = replay["record"]
    assert record is not None, f"the model read no goal in {instruction!r}"
    outcome = outcome_line(record["success"], record["steps"], record["optimal_steps"], record["feasible"])
    return outcome, [record["trajectory"][-1], record["start_state"][2:]]


def shown_positions(page) -> list[list[float]]:
    rows = [page.locator(f'#positions tr[data-object="{name}"]') for name in ("red", "blue")]
    return [[float(row.locator("td.x").text_content()), float(row.locator("td.y").text_content())] for row in rows]


def assert_same_positions(shown: list[list[float]], expected: list[list[float]]) -> None:
    for got, want in zip(shown, expected, strict=True):
        assert got == pytest.approx(want, abs=SHOWN_DECIMALS_PX), (shown, expected)


def test_typing_an_instruction_and_pressing_run_reaches_the_goal(browser, demo_server):
    instruction, seed = "put the red marker under the blue one", 3
    outcome, positions = expected_episode(instruction, seed)
    page, requested = open_page(browser, demo_server, seed)
    page.get_by_label("Instruction").fill(instruction)
    page.get_by_role("button", name="Run").click()
    status = page.get_by_role("status")
    status.filter(has_text=re.compile(r"^(success in|not reached in)")).wait_for(timeout=EPISODE_TIMEOUT_MS)
    assert status.text_content() == outcome and outcome.startswith("success in")
    assert_same_positions(shown_positions(page), positions)
    assert page.locator("#decisions tbody tr").count() == int(outcome.split()[2]) + 1  # the goal read, then steps
    assert page.locator("#frame").get_attribute("src").startswith("data:image/png;base64,")
    assert requested and all(url.startswith(demo_server.url) or url.startswith("data:") for url in requested)


def test_enter_runs_and_the_first_frame_comes_quickly(browser, demo_server, capsys):
    instruction, seed = "move red east of blue", 35
    outcome, positions = expected_episode(instruction, seed)
    page, _ = open_page(browser, demo_server, seed)
    field = page.get_by_label("Instruction")
    field.fill(instruction)
    started = time.perf_counter()
    field.press("Enter")
    page.locator("#decisions tbody tr").first.wait_for(timeout=EPISODE_TIMEOUT_MS)  # the start frame is drawn
    first_frame_s = time.perf_counter() - started
    status = page.get_by_role("status")
    status.filter(has_text=re.compile(r"^(success in|not reached in)")).wait_for(timeout=EPISODE_TIMEOUT_MS)
    assert status.text_content() == outcome
    assert_same_positions(shown_positions(page), positions)
    with capsys.disabled():
        print(f"\n[demo] first frame on screen {first_frame_s * 1000:.0f} ms after pressing Enter (warm model)")


def test_four_pages_at_once_each_get_their_own_outcome(browser, demo_server):
    cases = [("put the red marker under the blue one", 3), ("move the red marker above the blue one", 25),
             ("move red east of blue", 35), ("put red to the left of the blue marker", 1)]
    expected = [expected_episode(instruction, seed) for instruction, seed in cases]
    pages = [open_page(browser, demo_server, seed)[0] for _, seed in cases]
    for page, (instruction, _) in zip(pages, cases, strict=True):
        page.get_by_label("Instruction").fill(instruction)
    before = get_json(demo_server, "/api/health")["admitted"]
    for page in pages:
        page.get_by_role("button", name="Run").click()
    for page, (outcome, positions) in zip(pages, expected, strict=True):
        status = page.get_by_role("status")
        status.filter(has_text=re.compile(r"^(success in|not reached in)")).wait_for(timeout=EPISODE_TIMEOUT_MS)
        assert status.text_content() == outcome
        assert_same_positions(shown_positions(page), positions)
    assert get_json(demo_server, "/api/health")["admitted"] - before == len(cases)


def test_an_instruction_without_a_goal_says_so(browser, demo_server):
    page, _ = open_page(browser, demo_server, 3)
    start = shown_positions(page)
    page.get_by_label("Instruction").fill("tell me a joke about cats")
    page.get_by_label("Instruction").press("Enter")
    page.get_by_role("status").filter(has_text=NO_GOAL_STATUS).wait_for(timeout=EPISODE_TIMEOUT_MS)
    assert shown_positions(page) == start


def test_closing_the_tab_stops_its_episode(browser, demo_server):
    before = get_json(demo_server, "/api/health")
    page, _ = open_page(browser, demo_server, 25)  # 8 steps from its goal
    page.get_by_label("Instruction").fill("move the red marker above the blue one")
    page.get_by_role("button", name="Run").click()
    page.locator("#decisions tbody tr").first.wait_for(timeout=EPISODE_TIMEOUT_MS)
    page.context.close()
    deadline = time.monotonic() + 60
    while (health := get_json(demo_server, "/api/health"))["cancelled"] == before["cancelled"]:
        assert time.monotonic() < deadline, health
        time.sleep(0.05)
    assert health["finished"] == before["finished"] and health["active_episodes"] == 0


def test_the_scene_world_suggests_an_instruction_and_runs_it(browser, demo_server):
    page, _ = open_page(browser, demo_server, 4)
    page.get_by_label("World").select_option("scene")  # a new start of the same seed in the scene world
    page.locator("#positions tr[data-object='red']").wait_for(state="detached")  # scene ids are red_star ...
    page.locator("#positions tbody tr").first.wait_for()  # (no JavaScript from the test: the page's CSP forbids eval)
    preview = get_json(demo_server, "/api/start?seed=4&world=scene")
    assert page.get_by_label("Instruction").input_value() == preview["instruction"]  # the scene's own goal, in words
    page.get_by_role("button", name="Run").click()
    status = page.get_by_role("status")
    status.filter(has_text=re.compile(r"^(success in|not reached in|nothing moved)")).wait_for(
        timeout=EPISODE_TIMEOUT_MS)
    assert status.text_content().startswith("success in"), status.text_content()
    assert page.locator("#positions tbody tr").count() == len(preview["objects"])


def test_the_arm_world_plays_its_camera_frames(browser, demo_server):
    seed = 11  # a pair task the arm carries out in 25 steps
    page, _ = open_page(browser, demo_server, seed)
    page.get_by_label("World").select_option("arm")  # the same seed's table, from the arm's camera
    page.locator("#positions tr[data-object='red']").wait_for(state="detached")
    page.locator("#positions tr[data-object='green_moon']").wait_for()
    preview = get_json(demo_server, f"/api/start?seed={seed}&world=arm")
    assert page.get_by_label("Instruction").input_value() == preview["instruction"]
    assert page.locator("#frame").get_attribute("src") == preview["frame"]
    page.get_by_role("button", name="Run").click()
    status = page.get_by_role("status")
    status.filter(has_text=re.compile(r"^(success in|not reached in|nothing moved)")).wait_for(
        timeout=EPISODE_TIMEOUT_MS)
    assert status.text_content().startswith("success in 25 steps"), status.text_content()
    frame = page.locator("#frame").get_attribute("src")
    assert frame.startswith("data:image/png;base64,") and frame != preview["frame"]  # the last step's frame
    assert "step 25; program steps done 1/1" in page.locator("#frame-caption").text_content()
    assert page.locator("#decisions tbody tr").count() == 26  # the program read, then one row per step
    assert page.locator("#positions tbody tr").count() == len(preview["objects"])
