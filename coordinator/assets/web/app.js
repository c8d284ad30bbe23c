// The sketch page: draw (Pointer Events: pen, mouse or finger), see where
// the robots will go, press Done, watch the swarm form. Plain JS, no
// framework, nothing fetched from the internet.
"use strict";

const $ = (id) => document.getElementById(id);
const PALETTE = ["#1f77b4", "#d62728", "#2c8c2c", "#9467bd", "#8c564b", "#c85200",
  "#1782a0", "#787814", "#be3c96"];
const SPARE = "#a5a5a5";
const INK_WIDTH_M = 0.0175; // stroke width, metres (about 7 px in the upload)
const MIN_STEP_M = 0.004;   // points closer than this are not kept
const TOLERANCE_M = 0.025;  // the paper's convergence tolerance per edge

const S = {
  cfg: null,
  strokes: [],        // {points: [[x, y], ...] metres, joined: bool}
  joinNext: false,    // the next stroke carries on from the last one
  active: null,       // {pointerId, stroke}
  version: 0,         // bumped on every change of the drawing
  sentVersion: -1,    // the version last formed
  preview: null,      // {targets, edges} of the current drawing
  previewSeq: 0,
  previewTimer: 0,
  previewPending: false, // a preview is scheduled or on its way
  formation: null,    // the formation in force (server JSON)
  formationEpoch: 0,
  awaitEpoch: 0,      // after Done: ignore frames older than this epoch
  frame: null,
  trails: [],
  localError: null,   // a refusal shown until the next action
  planning: false,
  study: null,        // {token, participant, drawings}
  scale: 1,           // CSS pixels per metre
  dirty: true,
};

// What the tests read: the page's state, and frames received and when.
window.__sketch = S;
window.__stream = { frames: 0, firstMs: 0, lastMs: 0, firstStep: 0, lastStep: 0 };

// ---------------------------------------------------------------- geometry

function arenaSize() { return S.cfg ? S.cfg.arena : [3.2, 2.0]; }
function inner() {
  const [w, h] = arenaSize();
  const m = S.cfg ? S.cfg.margin : 0.2;
  return { x0: -w / 2 + m, x1: w / 2 - m, y0: -h / 2 + m, y1: h / 2 - m };
}
function toPx(p) {
  const [w, h] = arenaSize();
  return [(p[0] + w / 2) * S.scale, (h / 2 - p[1]) * S.scale];
}
function toMetres(cx, cy) {
  const [w, h] = arenaSize();
  const b = inner();
  const x = Math.min(b.x1, Math.max(b.x0, cx / S.scale - w / 2));
  const y = Math.min(b.y1, Math.max(b.y0, h / 2 - cy / S.scale));
  return [x, y];
}

function resize() {
  const [w, h] = arenaSize();
  const stage = $("stage");
  const maxW = Math.min(document.documentElement.clientWidth - 32, 1200);
  const maxH = Math.max(240, window.innerHeight - 230);
  const cssW = Math.floor(Math.min(maxW, maxH * w / h));
  const cssH = Math.floor(cssW * h / w);
  stage.style.width = cssW + "px";
  stage.style.height = cssH + "px";
  S.scale = cssW / w;
  const dpr = window.devicePixelRatio || 1;
  for (const c of [$("arena"), $("ink")]) {
    c.width = Math.round(cssW * dpr);
    c.height = Math.round(cssH * dpr);
    c.getContext("2d").setTransform(dpr, 0, 0, dpr, 0, 0);
  }
  S.dirty = true;
}

// ---------------------------------------------------------------- drawing

// One stroke as a smooth path: quadratic curves through the midpoints of
// its points; a joined stroke starts with a line from the previous end.
function tracePath(ctx, stroke, prev, map) {
  const pts = stroke.points.map(map);
  if (pts.length === 0) return;
  ctx.beginPath();
  if (stroke.joined && prev && prev.points.length) {
    const a = map(prev.points[prev.points.length - 1]);
    ctx.moveTo(a[0], a[1]);
    ctx.lineTo(pts[0][0], pts[0][1]);
  } else {
    ctx.moveTo(pts[0][0], pts[0][1]);
  }
  if (pts.length === 1) {
    ctx.lineTo(pts[0][0] + 0.01, pts[0][1]);
  }
  for (let i = 1; i < pts.length - 1; i++) {
    const mx = (pts[i][0] + pts[i + 1][0]) / 2, my = (pts[i][1] + pts[i + 1][1]) / 2;
    ctx.quadraticCurveTo(pts[i][0], pts[i][1], mx, my);
  }
  if (pts.length > 1) ctx.lineTo(pts[pts.length - 1][0], pts[pts.length - 1][1]);
  ctx.stroke();
}

function drawStrokes(ctx, map, width, colour) {
  ctx.lineCap = "round";
  ctx.lineJoin = "round";
  ctx.lineWidth = width;
  ctx.strokeStyle = colour;
  S.strokes.forEach((s, i) => tracePath(ctx, s, S.strokes[i - 1], map));
}

function renderInk() {
  const c = $("ink"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  const faded = S.formation && S.sentVersion === S.version;
  drawStrokes(ctx, toPx, Math.max(2, INK_WIDTH_M * S.scale), faded ? "rgba(22,24,29,0.28)" : "#16181d");
}

// The drawing as the planner gets it: the inner (drawable) rectangle at
// upload_px_per_m, black on white, as a PNG.
function drawingPng() {
  const b = inner(), k = S.cfg.upload_px_per_m;
  const c = document.createElement("canvas");
  c.width = Math.round((b.x1 - b.x0) * k);
  c.height = Math.round((b.y1 - b.y0) * k);
  const ctx = c.getContext("2d");
  ctx.fillStyle = "white";
  ctx.fillRect(0, 0, c.width, c.height);
  drawStrokes(ctx, (p) => [(p[0] - b.x0) * k, (b.y1 - p[1]) * k], INK_WIDTH_M * k, "black");
  return new Promise((resolve) => c.toBlob(resolve, "image/png"));
}

// ---------------------------------------------------------------- arena view

function disc(ctx, p, r, fill, stroke) {
  const [x, y] = toPx(p);
  ctx.beginPath();
  ctx.arc(x, y, r * S.scale, 0, 2 * Math.PI);
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
}

function line(ctx, a, b) {
  const pa = toPx(a), pb = toPx(b);
  ctx.beginPath();
  ctx.moveTo(pa[0], pa[1]);
  ctx.lineTo(pb[0], pb[1]);
  ctx.stroke();
}

function renderArena() {
  const c = $("arena"), ctx = c.getContext("2d");
  const [w, h] = arenaSize();
  ctx.clearRect(0, 0, c.width, c.height);
  ctx.fillStyle = "#e9ecf1";
  ctx.fillRect(0, 0, w * S.scale, h * S.scale);
  const b = inner();
  const tl = toPx([b.x0, b.y1]), br = toPx([b.x1, b.y0]);
  ctx.fillStyle = "white";
  ctx.fillRect(tl[0], tl[1], br[0] - tl[0], br[1] - tl[1]);
  const r = (S.cfg ? S.cfg.robot_diameter_m : 0.11) / 2;

  // Preview of the drawing being made: where the robots would go.
  if (S.preview && S.sentVersion !== S.version) {
    ctx.lineWidth = 1.5;
    ctx.strokeStyle = "rgba(31,111,209,0.35)";
    for (const [i, j] of S.preview.edges) line(ctx, S.preview.targets[i], S.preview.targets[j]);
    for (const q of S.preview.targets) disc(ctx, q, r * 0.7, "rgba(31,111,209,0.55)");
  }

  const f = S.formation;
  const poses = S.frame ? S.frame.poses : [];
  if (f) {
    // The shape the robots are sent to, and its graph.
    ctx.setLineDash([5, 5]);
    ctx.lineWidth = 1;
    ctx.strokeStyle = "#b9bfc9";
    for (const [i, j] of f.edges) line(ctx, f.placed[i], f.placed[j]);
    ctx.setLineDash([]);
    ctx.lineWidth = 1.5;
    f.placed.forEach((q, i) => disc(ctx, q, r, null, PALETTE[i % PALETTE.length] + "88"));
  }
  // Paths.
  ctx.lineWidth = 2;
  S.trails.forEach((trail, k) => {
    if (trail.length < 2) return;
    const i = f ? f.robot_for_target.indexOf(k) : -1;
    ctx.strokeStyle = i >= 0 ? PALETTE[i % PALETTE.length] + "77" : "rgba(150,150,150,0.35)";
    ctx.beginPath();
    trail.forEach((p, n) => {
      const [x, y] = toPx(p);
      if (n === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    ctx.stroke();
  });
  // The graph between the robots holding the targets: green when the edge
  // holds its length within the tolerance.
  if (f && poses.length) {
    ctx.lineWidth = 2.5;
    for (const [i, j, d] of f.edges) {
      const a = poses[f.robot_for_target[i]], b2 = poses[f.robot_for_target[j]];
      if (!a || !b2) continue;
      const err = Math.abs(Math.hypot(a[0] - b2[0], a[1] - b2[1]) - d);
      ctx.strokeStyle = err <= TOLERANCE_M ? "rgba(44,140,44,0.85)" : "rgba(200,120,40,0.7)";
      line(ctx, a, b2);
    }
  }
  // Robots: discs with a heading tick.
  poses.forEach((p, k) => {
    const i = f ? f.robot_for_target.indexOf(k) : -1;
    const colour = i >= 0 ? PALETTE[i % PALETTE.length] : SPARE;
    ctx.lineWidth = 1;
    disc(ctx, p, r, colour, "#20232a");
    ctx.lineWidth = 3;
    ctx.strokeStyle = "#20232a";
    line(ctx, [p[0], p[1]], [p[0] + 1.6 * r * Math.cos(p[2]), p[1] + 1.6 * r * Math.sin(p[2])]);
  });
}

function frameLoop() {
  if (S.dirty && S.cfg) {
    S.dirty = false;
    renderArena();
    renderInk();
  }
  requestAnimationFrame(frameLoop);
}

// ---------------------------------------------------------------- status

function setStatus(state, text) {
  const el = $("status");
  el.dataset.state = state;
  el.dataset.epoch = String(S.frame ? S.frame.epoch : 0);
  if (el.textContent !== text) el.textContent = text;
}

function showStatus() {
  if (S.localError) return setStatus("error", S.localError);
  if (S.planning) return setStatus("planning", "Planning the shape\u2026");
  const f = S.frame;
  if (!f) return setStatus("idle", "Connecting to the robots\u2026");
  if (f.epoch < S.awaitEpoch) return setStatus("moving", "Sending the shape to the robots\u2026");
  setStatus(f.state, f.text);
}

function hint(text, warn) {
  const el = $("hint");
  el.textContent = text || "\u00a0";
  el.classList.toggle("warn", !!warn);
}

// ---------------------------------------------------------------- server

async function api(path, body, json) {
  const headers = {};
  if (S.study) headers["x-study-token"] = S.study.token;
  if (json) headers["content-type"] = "application/json";
  else if (body) headers["content-type"] = "image/png";
  const res = await fetch(path, { method: body === undefined ? "GET" : "POST", headers, body });
  let data = null;
  try { data = await res.json(); } catch (_) { data = null; }
  if (!res.ok) {
    const msg = data && data.error ? data.error : `The server answered ${res.status}`;
    throw new Error(msg);
  }
  return data;
}

async function loadFormation() {
  try {
    const d = await api("/api/formation");
    S.formation = d.formation;
    S.formationEpoch = d.epoch;
    S.trails = [];
    S.dirty = true;
  } catch (_) { /* the next frame tries again */ }
}

function connect() {
  const es = new EventSource("/api/stream");
  es.addEventListener("frame", (ev) => {
    const f = JSON.parse(ev.data);
    const st = window.__stream;
    const now = performance.now();
    if (st.frames === 0) { st.firstMs = now; st.firstStep = f.step; }
    st.frames += 1;
    st.lastMs = now;
    st.lastStep = f.step;
    if (f.epoch !== S.formationEpoch) {
      S.formationEpoch = f.epoch;
      loadFormation();
    }
    f.poses.forEach((p, k) => {
      const t = S.trails[k] || (S.trails[k] = []);
      const last = t[t.length - 1];
      if (!last || Math.hypot(last[0] - p[0], last[1] - p[1]) > 0.005) t.push([p[0], p[1]]);
    });
    S.frame = f;
    S.dirty = true;
    showStatus();
  });
  es.onerror = () => {
    if (es.readyState === EventSource.CLOSED) {
      setStatus("error", "The server stopped: restart it, then reload the page");
    }
  };
}

// ---------------------------------------------------------------- actions

function changed() {
  S.version += 1;
  S.localError = null;
  S.dirty = true;
  showStatus();
  schedulePreview();
}

function schedulePreview() {
  clearTimeout(S.previewTimer);
  if (S.strokes.length === 0) {
    S.previewSeq += 1;
    S.previewPending = false;
    S.preview = null;
    $("hint").dataset.targets = "0";
    hint("");
    return;
  }
  S.previewPending = true;
  S.previewTimer = setTimeout(preview, 250);
}

async function preview() {
  const seq = ++S.previewSeq;
  try {
    const png = await drawingPng();
    const p = await api("/api/preview", png);
    if (seq !== S.previewSeq) return;
    S.preview = p;
    $("hint").dataset.targets = String(p.targets.length);
    const n = p.targets.length;
    hint(`${n} ${n === 1 ? "robot" : "robots"} will go to the blue dots`);
  } catch (e) {
    if (seq !== S.previewSeq) return;
    S.preview = null;
    $("hint").dataset.targets = "0";
    hint(e.message, true);
  }
  S.previewPending = false;
  S.dirty = true;
}

async function done() {
  if (S.planning) return;
  S.planning = true;
  S.localError = null;
  showStatus();
  try {
    const png = await drawingPng();
    const r = await api("/api/form", png);
    S.awaitEpoch = r.epoch;
    S.sentVersion = S.version;
    S.formation = r.formation;
    S.formationEpoch = r.epoch;
    S.trails = [];
    const n = r.formation.placed.length;
    hint(`${n} ${n === 1 ? "robot is" : "robots are"} forming your drawing. Draw again to give them a new shape`);
    if (S.study) {
      S.study.drawings += 1;
      $("finish").disabled = false;
    }
  } catch (e) {
    S.localError = e.message;
  }
  S.planning = false;
  S.dirty = true;
  showStatus();
}

function setJoin(join) {
  S.joinNext = join;
  $("newline").setAttribute("aria-pressed", String(!join && S.strokes.length > 0));
}

function undo() {
  const s = S.strokes.pop();
  if (!s) return;
  setJoin(s.joined);
  changed();
}

function clearDrawing() {
  S.strokes = [];
  S.preview = null;
  setJoin(false);
  changed();
}

// ---------------------------------------------------------------- pointer

function pointAt(ev) {
  const rect = $("ink").getBoundingClientRect();
  return toMetres(ev.clientX - rect.left, ev.clientY - rect.top);
}

function addPoint(stroke, p) {
  const last = stroke.points[stroke.points.length - 1];
  if (!last || Math.hypot(p[0] - last[0], p[1] - last[1]) >= MIN_STEP_M) stroke.points.push(p);
}

function onDown(ev) {
  if (S.active || (ev.pointerType === "mouse" && ev.button !== 0)) return;
  ev.preventDefault();
  $("ink").setPointerCapture(ev.pointerId);
  const stroke = { points: [pointAt(ev)], joined: S.joinNext && S.strokes.length > 0 };
  S.strokes.push(stroke);
  S.active = { pointerId: ev.pointerId, stroke };
  $("newline").setAttribute("aria-pressed", "false");
  S.localError = null;
  S.version += 1;
  S.dirty = true;
  showStatus();
}

function onMove(ev) {
  if (!S.active || ev.pointerId !== S.active.pointerId) return;
  const events = ev.getCoalescedEvents ? ev.getCoalescedEvents() : [ev];
  for (const e of (events.length ? events : [ev])) addPoint(S.active.stroke, pointAt(e));
  S.version += 1;
  S.dirty = true;
}

function onUp(ev) {
  if (!S.active || ev.pointerId !== S.active.pointerId) return;
  addPoint(S.active.stroke, pointAt(ev));
  S.active = null;
  setJoin(true);
  changed();
}

// ---------------------------------------------------------------- study

function show(id) {
  for (const s of ["intro", "draw", "survey", "thanks"]) $(s).hidden = s !== id;
  if (id === "draw") resize();
}

function buildSurvey() {
  const body = $("sus-items");
  body.textContent = "";
  S.cfg.sus_items.forEach((text, k) => {
    const tr = document.createElement("tr");
    const td = document.createElement("td");
    td.textContent = `${k + 1}. ${text}`;
    tr.appendChild(td);
    for (let v = 1; v <= 5; v++) {
      const cell = document.createElement("td");
      const input = document.createElement("input");
      input.type = "radio";
      input.name = `item${k + 1}`;
      input.value = String(v);
      input.id = `sus-${k + 1}-${v}`;
      input.setAttribute("aria-label", `statement ${k + 1}: ${v}`);
      cell.appendChild(input);
      tr.appendChild(cell);
    }
    body.appendChild(tr);
  });
}

function answers() {
  const out = [];
  for (let k = 1; k <= 10; k++) {
    const c = document.querySelector(`input[name="item${k}"]:checked`);
    out.push(c ? Number(c.value) : 0);
  }
  return out;
}

async function startParticipant() {
  try {
    const r = await api("/api/study/start", "", true);
    S.study = { token: r.token, participant: r.participant, drawings: 0 };
    $("finish").disabled = true;
    clearDrawing();
    show("draw");
  } catch (e) {
    alert(e.message);
  }
}

async function sendAnswers(ev) {
  ev.preventDefault();
  try {
    const r = await api("/api/study/answers", JSON.stringify({ answers: answers() }), true);
    $("thanks-text").textContent =
      `Your answers are saved (participant ${r.participant}, ${r.drawings} drawings).`;
    $("thanks").dataset.sus = String(r.sus);
    show("thanks");
  } catch (e) {
    $("sus-error").textContent = e.message;
  }
}

function nextParticipant() {
  S.study = null;
  $("sus").reset();
  $("submit-sus").disabled = true;
  show("intro");
}

// ---------------------------------------------------------------- start

async function main() {
  S.cfg = await api("/api/config");
  const ink = $("ink");
  ink.addEventListener("pointerdown", onDown);
  ink.addEventListener("pointermove", onMove);
  ink.addEventListener("pointerup", onUp);
  ink.addEventListener("pointercancel", onUp);
  $("newline").addEventListener("click", () => { setJoin(false); $("newline").setAttribute("aria-pressed", "true"); });
  $("undo").addEventListener("click", undo);
  $("clear").addEventListener("click", clearDrawing);
  $("done").addEventListener("click", done);
  window.addEventListener("resize", resize);
  if (S.cfg.study) {
    buildSurvey();
    $("finish-row").hidden = false;
    $("start").addEventListener("click", startParticipant);
    $("finish").addEventListener("click", () => show("survey"));
    $("sus").addEventListener("change", () => {
      $("submit-sus").disabled = answers().includes(0);
    });
    $("sus").addEventListener("submit", sendAnswers);
    $("next").addEventListener("click", nextParticipant);
    show("intro");
  } else {
    show("draw");
  }
  resize();
  connect();
  requestAnimationFrame(frameLoop);
}

main().catch((e) => setStatus("error", `The page could not start: ${e.message}`));
