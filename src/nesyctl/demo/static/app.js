// The nesyctl demo page: a thin client. The server owns the episode; this script posts what was typed and
// draws what each server-sent event carries (the env's own frame, the objects' positions, the decision).
"use strict";

const CURVE_CLIP = 1.5; // the distance chart's y axis stops here, as the report's figures do
const $ = (id) => document.getElementById(id);
const page = { config: null, seed: null, suggestion: "", running: null, curve: [], horizon: null };
const TICK_STEPS = [1, 2, 5, 10, 20, 50, 100]; // the chart's step ticks: at most 10 of them

function setStatus(text, kind) {
  const status = $("status");
  status.textContent = text;
  status.dataset.kind = kind || "info";
}

function cell(row, text, className) {
  const td = document.createElement("td");
  td.textContent = text;
  if (className) td.className = className;
  row.appendChild(td);
  return td;
}

function showFrame(frame, caption) {
  $("frame").dataset.world = $("world").value; // the arm's camera frame is scaled smoothly, the boards by pixel
  if (frame) $("frame").src = frame;
  if (caption) $("frame-caption").textContent = caption;
}

function showObjects(objects) {
  const body = $("positions").tBodies[0];
  body.replaceChildren();
  for (const object of objects) {
    const row = document.createElement("tr");
    row.dataset.object = object.id;
    const name = document.createElement("th");
    name.scope = "row";
    name.textContent = object.held ? `${object.id} (held)` : object.id;
    row.appendChild(name);
    cell(row, object.x.toFixed(1), "x");
    cell(row, object.y.toFixed(1), "y");
    body.appendChild(row);
  }
}

function addDecision(step, decision, distance) {
  const row = document.createElement("tr");
  cell(row, String(step));
  const answer = decision.raw || decision.relation || "";
  cell(row, decision.source ? `${answer} (${decision.source})` : answer, "json");
  cell(row, decision.confidence == null ? "-" : decision.confidence.toFixed(3));
  cell(row, decision.latency_ms == null ? "-" : decision.latency_ms.toFixed(0));
  cell(row, distance == null ? "-" : distance.toFixed(3));
  $("decisions").tBodies[0].appendChild(row);
}

function svg(name, attributes, text) {
  const element = document.createElementNS("http://www.w3.org/2000/svg", name);
  for (const [key, value] of Object.entries(attributes)) element.setAttribute(key, value);
  if (text !== undefined) element.textContent = text;
  return element;
}

// The distance curve: integer step ticks, y from 0 to 1 (or to CURVE_CLIP, beyond which it is clipped).
function drawCurve() {
  const chart = $("distance-chart");
  chart.replaceChildren();
  const horizon = page.horizon || (page.config ? page.config.horizon : 20);
  const left = 40, right = 370, top = 10, bottom = 160;
  const peak = Math.max(1, ...page.curve);
  const yMax = Math.min(CURVE_CLIP, peak);
  const x = (t) => left + (right - left) * t / horizon;
  const y = (v) => bottom - (bottom - top) * Math.min(v, yMax) / yMax;
  chart.appendChild(svg("line", { x1: left, y1: bottom, x2: right, y2: bottom, class: "axis" }));
  chart.appendChild(svg("line", { x1: left, y1: top, x2: left, y2: bottom, class: "axis" }));
  const every = TICK_STEPS.find((e) => horizon / e <= 10) || Math.ceil(horizon / 10);
  for (let t = 0; t <= horizon; t += every) {
    chart.appendChild(svg("text", { x: x(t), y: bottom + 14, class: "tick", "text-anchor": "middle" }, String(t)));
  }
  for (const v of [0, 0.5, 1, 1.5].filter((v) => v <= yMax)) {
    chart.appendChild(svg("text", { x: left - 6, y: y(v) + 4, class: "tick", "text-anchor": "end" }, v.toFixed(1)));
    chart.appendChild(svg("line", { x1: left, y1: y(v), x2: right, y2: y(v), class: "grid" }));
  }
  chart.appendChild(svg("text", { x: (left + right) / 2, y: bottom + 28, class: "label", "text-anchor": "middle" },
    "step t"));
  if (!page.curve.length) return;
  const points = page.curve.map((v, t) => `${x(t)},${y(v)}`).join(" ");
  chart.appendChild(svg("polyline", { points, class: "curve" }));
  page.curve.forEach((v, t) => chart.appendChild(svg("circle", { cx: x(t), cy: y(v), r: 3, class: "point" })));
  if (peak > CURVE_CLIP) {
    chart.appendChild(svg("text", { x: right, y: top + 10, class: "tick", "text-anchor": "end" },
      `clipped at ${CURVE_CLIP}: reached ${peak.toFixed(2)}`));
  }
}

function clearEpisode() {
  $("decisions").tBodies[0].replaceChildren();
  page.curve = [];
  page.horizon = null;
  drawCurve();
}

async function errorLine(response) {
  try {
    const body = await response.json();
    if (body.error) return body.error;
  } catch (ignored) { /* not JSON: fall through */ }
  return `the server answered ${response.status} ${response.statusText}`;
}

// A start state from the server: the seed in the page's address (?seed=N) the first time, a random one after.
async function newStart(seed) {
  if (page.running) page.running.abort();
  clearEpisode();
  const params = new URLSearchParams({ world: $("world").value });
  if (seed != null) params.set("seed", seed);
  const response = await fetch(`/api/start?${params}`);
  if (!response.ok) return setStatus(await errorLine(response), "error");
  const start = await response.json();
  page.seed = start.seed;
  const field = $("instruction");
  if (!field.value.trim() || field.value === page.suggestion) field.value = start.instruction;
  page.suggestion = start.instruction;
  showFrame(start.frame, `start #${start.seed}; shaded: the goal of "${start.instruction}"`);
  showObjects(start.objects);
  setStatus(`new start #${start.seed}: type an instruction and press Enter or Run`);
}

// The arm world's step info: how many program steps are done, what is held, what was knocked.
function programProgress(message) {
  if (!message.completed) return "";
  const parts = [`program steps done ${message.completed.filter(Boolean).length}/${message.completed.length}`];
  if (message.held) parts.push(`holding ${message.held}`);
  if (message.displaced && message.displaced.length) parts.push(`displaced: ${message.displaced.join(", ")}`);
  if (message.fallen && message.fallen.length) parts.push(`fallen: ${message.fallen.join(", ")}`);
  return `; ${parts.join("; ")}`;
}

function onEvent(name, message) {
  if (name === "start") {
    const goal = message.goal;
    page.horizon = message.horizon || null; // the arm's: 100 steps per program step
    showObjects(message.objects);
    if (message.frame) showFrame(message.frame, `start #${message.seed}; the goal the model read: ${goal.relation}`);
    addDecision(0, { ...goal, source: "the goal, read on the start state" }, message.normalized_distance);
    if (message.normalized_distance != null) page.curve.push(message.normalized_distance);
  } else if (name === "step") {
    showObjects(message.objects);
    showFrame(message.frame, `start #${page.seed}, step ${message.step}${programProgress(message)}`);
    addDecision(message.step, message.decision, message.normalized_distance);
    page.curve.push(message.normalized_distance);
  }
  drawCurve();
  if (message.status) setStatus(message.status, name === "failure" ? "error" : name === "end" ? "done" : "info");
}

// Server-sent events over fetch (EventSource cannot POST): blocks separated by a blank line.
async function readEvents(response, signal) {
  const reader = response.body.getReader();
  const decoder = new TextDecoder();
  let buffer = "", ended = false;
  while (!signal.aborted) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, { stream: true });
    const blocks = buffer.split(/\r?\n\r?\n/);
    buffer = blocks.pop();
    for (const block of blocks) {
      if (signal.aborted) break;
      let name = "message", data = "";
      for (const line of block.split(/\r?\n/)) {
        if (line.startsWith("event:")) name = line.slice(6).trim();
        else if (line.startsWith("data:")) data += line.slice(5).trimStart();
      }
      if (!data) continue; // a keep-alive comment
      onEvent(name, JSON.parse(data));
      ended = ended || name === "end" || name === "failure";
    }
  }
  return ended;
}

async function run(event) {
  event.preventDefault();
  const instruction = $("instruction").value.trim();
  if (!instruction) return setStatus("type an instruction first, e.g. \"put red under blue\"", "error");
  if (page.running) page.running.abort();
  const controller = new AbortController();
  page.running = controller;
  clearEpisode();
  setStatus(`reading "${instruction}"`);
  const body = { instruction, method: $("method").value, model: $("model").value, seed: page.seed,
    world: $("world").value };
  try {
    const response = await fetch("/api/episodes", {
      method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body),
      signal: controller.signal,
    });
    if (!response.ok) return setStatus(await errorLine(response), "error");
    const ended = await readEvents(response, controller.signal);
    if (!ended && !controller.signal.aborted) setStatus("the server closed the stream before the episode ended", "error");
  } catch (error) {
    if (!controller.signal.aborted) setStatus(`cannot reach the demo server (${error.message}); is it still running?`, "error");
  } finally {
    if (page.running === controller) page.running = null;
  }
}

function fill(select, options, chosen) {
  for (const option of options) {
    const element = document.createElement("option");
    element.value = option.id;
    element.textContent = option.label;
    element.selected = option.id === chosen;
    select.appendChild(element);
  }
}

async function init() {
  $("run").disabled = true; // until the first start state has arrived
  $("run-form").addEventListener("submit", run);
  $("new-start").addEventListener("click", () => newStart());
  $("world").addEventListener("change", () => newStart(page.seed));
  drawCurve();
  const response = await fetch("/api/config");
  if (!response.ok) return setStatus(await errorLine(response), "error");
  page.config = await response.json();
  fill($("model"), page.config.models.map((id) => ({ id, label: id })), page.config.default_model);
  fill($("method"), page.config.methods, "llm+dl");
  $("instruction").maxLength = page.config.max_instruction_chars;
  drawCurve();
  await newStart(new URLSearchParams(location.search).get("seed"));
  $("run").disabled = false;
}

init().catch((error) => setStatus(`the page could not start (${error.message})`, "error"));
