// The sketch page: draw (Pointer Events: pen, mouse or finger), see where
// the robots will go, press Done, watch the swarm form. Plain JS, no
// framework, nothing fetched from the internet.
//
// - Every pen-down starts a stroke of its own; New Line (pressed first)
//   joins the next stroke to the end of the last one with a straight line.
// - After Done the drawing is redrawn, faint, where the swarm forms it
//   (turned and shifted like the placed shape), and the next stroke starts
//   a new drawing.
// - The arena shows the robots and the shape's outline (the links between
//   robots that follow the drawn strokes); "Show connections" adds the
//   rigid graph that holds the shape.
// - A phone held upright sees the arena turned a quarter turn, so it fills
//   the screen; everything (ink, robots) is drawn in the same turned view.
// - The text box sets typed text in the robots' font (POST /api/text, the
//   same rendering as `coordinator plan --text`) as the drawing's ink;
//   strokes may be added to it.
// - The storyboard: Add frame keeps the drawing (the PNG Done would send,
//   and its options); Play forms the frames in turn over the same API as
//   Done, each from where the robots stand, holding each formed one.
// - Once a shape has formed: Draw path (one stroke over the arena) and Go
//   send it along the path (POST /api/path); Move lets the mouse or a
//   finger drag it (Shift-drag or the round handle turns it, two fingers
//   move and turn it) and the swarm follows live (POST /api/drag, at most
//   one pose in flight). The frames' `reference` says where the shared
//   reference has the shape; its rings and ink are drawn there.
// The arena itself is drawn by arena.js, which the replay page shares.
"use strict";

const $ = (id) => document.getElementById(id);
const INK_WIDTH_M = Arena.INK_WIDTH_M;
const MIN_STEP_M = 0.004;   // points closer than this are not kept
const STUDY_KEY = "sketchswarm-study"; // the tab's participant (sessionStorage)
const MAX_FRAMES = 12;      // frames a storyboard may hold
const DRAG_EVERY_MS = 80;   // a drag pose at most this often
const HANDLE_M = 0.18;      // the turn handle stands this far beyond the shape

const S = {
  cfg: null,
  strokes: [],        // {points: [[x, y], ...] metres, joined: bool}
  base: null,         // typed text under the strokes: {img (black on transparent), rect (metres), text}
  joinNext: false,    // New Line pressed: the next stroke starts at the last end
  active: null,       // {pointerId, stroke}
  version: 0,         // bumped on every change of the drawing
  sentVersion: -1,    // the version last formed
  formedInk: null,    // after Done: the strokes sent, drawn where the swarm forms them
  formedBase: null,   // after Done: the typed text sent with them
  freshNext: false,   // after Done or Add frame: the next stroke starts a new drawing
  frames: [],         // the storyboard: {png, options, strokes, base}
  play: null,         // while playing: {index, epoch, phase: "forming" | "holding", timer}
  playLog: [],        // frames seen formed in this play: {frame, epoch}
  kept: 0,            // the frame number the drawing was just kept as (0: none)
  overlay: null,      // the transform the formed ink was last drawn with
  preview: null,      // {targets, edges, outline} of the current drawing
  previewError: null,
  previewSeq: 0,
  previewTimer: 0,
  previewPending: false, // a preview is scheduled or on its way
  formation: null,    // the formation in force (server JSON)
  placement: null,    // {rotation_deg, translation} of the drawing onto it
  outline: [],        // [i, j] target pairs the strokes join
  formationEpoch: 0,
  ownEpoch: 0,        // the epoch of this page's last Done
  awaitEpoch: 0,      // after Done: ignore frames older than this epoch
  frame: null,
  trails: [],
  localError: null,   // a refusal shown until the next action
  planning: false,
  sending: false,     // a Done's request is under way (one per drawing)
  sendingVersion: -1, // the drawing version it sends
  path: null,         // the path drawn for Go: {points: [[x, y], ...] metres}
  pathMode: false,    // Draw path pressed: the next stroke is the path
  pathActive: null,   // the pointer drawing the path
  pathSent: null,     // Go's answer: {epoch, path, from, start, length_m, ...}
  going: false,       // Go's request is under way
  moveMode: false,    // Move pressed: the pointer drags the shape
  drag: null,         // the hand on the shape: {pointers: Map id -> [x, y], start, base, turning}
  dragPose: null,     // the newest pose the hand gave {offset: [x, y], turn}, as the server kept it
  dragWant: null,     // a pose not sent yet: {pose, release}
  dragBusy: false,    // a drag request is under way
  dragLastMs: 0,
  dragSent: 0,        // drag requests answered (the tests read it)
  study: null,        // {token, participant, drawings}
  options: { upright: true, targets: "strokes", connections: false },
  rot: false,         // the arena drawn a quarter turn (phones held upright)
  scale: 1,           // CSS pixels per metre
  dirty: true,
};

// What the tests read: the page's state, and frames received and when.
window.__sketch = S;
window.__stream = { frames: 0, firstMs: 0, lastMs: 0, firstStep: 0, lastStep: 0 };

// ---------------------------------------------------------------- geometry

// S is the arena's view (cfg, rot, scale): see arena.js.
function inner() { return Arena.inner(S); }
function toPx(p) { return Arena.toPx(S, p); }
function toMetres(cx, cy) { return Arena.toMetres(S, cx, cy); }
// The placement as a function on arena points: p -> R p + t.
function placementMap(pl) { return Arena.placementMap(pl); }

// Fits the arena into the room the layout leaves it, turned when that
// gives it clearly more room (a phone held upright).
function resize() {
  if (Arena.fit(S, $("stage-box"), $("stage"), [$("arena"), $("ink")])) S.dirty = true;
}

// Whether there is a drawing: strokes, typed text or both.
function hasDrawing() { return S.strokes.length > 0 || !!S.base; }

function copyStrokes(strokes) {
  return strokes.map((s) => ({ points: s.points.slice(), joined: s.joined }));
}

// Where an image of the planner's sketch canvas lands in the drawable
// rectangle: scaled uniformly to fit and centred, as the planner scales
// any sketch (planner/src/scaling.rs), so typed text forms where it shows.
function fitRect(w, h) {
  const b = inner();
  const k = Math.max(w / (b.x1 - b.x0), h / (b.y1 - b.y0));
  const cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2, hw = w / k / 2, hh = h / k / 2;
  return { x0: cx - hw, x1: cx + hw, y0: cy - hh, y1: cy + hh };
}

// ---------------------------------------------------------------- drawing

const drawStrokes = Arena.drawStrokes;

function renderInk() {
  const c = $("ink"), ctx = c.getContext("2d");
  ctx.clearRect(0, 0, c.width, c.height);
  if (S.formedInk) return; // drawn on the arena, where the swarm forms it
  if (S.base) Arena.drawImageIn(ctx, S.base.img, S.base.rect, toPx, 1);
  drawStrokes(ctx, S.strokes, toPx, Math.max(2, INK_WIDTH_M * S.scale), "#16181d");
}

// The drawing as the planner gets it: the inner (drawable) rectangle at
// upload_px_per_m, black on white, as a PNG (arena orientation, whatever
// the view).
function drawingPng() {
  const b = inner(), k = S.cfg.upload_px_per_m;
  const c = document.createElement("canvas");
  c.width = Math.round((b.x1 - b.x0) * k);
  c.height = Math.round((b.y1 - b.y0) * k);
  const ctx = c.getContext("2d");
  ctx.fillStyle = "white";
  ctx.fillRect(0, 0, c.width, c.height);
  const map = (p) => [(p[0] - b.x0) * k, (b.y1 - p[1]) * k];
  if (S.base) Arena.drawImageIn(ctx, S.base.img, S.base.rect, map, 1);
  drawStrokes(ctx, S.strokes, map, INK_WIDTH_M * k, "black");
  return new Promise((resolve) => c.toBlob(resolve, "image/png"));
}

// ---------------------------------------------------------------- arena view

function renderArena() {
  // While a drawing is being made: where its robots would stand.
  const pv = S.preview && !S.formedInk && hasDrawing() ? S.preview : null;
  // This page's drawing, faint, where the swarm forms it.
  let ink = null;
  S.overlay = null;
  if (S.formedInk && S.placement) {
    ink = { strokes: S.formedInk, map: placementMap(S.placement) };
    if (S.formedBase) ink.image = { img: S.formedBase.img, rect: S.formedBase.rect };
    S.overlay = { rotation_deg: S.placement.rotation_deg, translation: S.placement.translation.slice() };
  }
  const moved = movedMap();
  const f = S.formation;
  const pivot = f && f.placed.length ? Arena.centroid(f.placed) : null;
  let ghost = null, handle = null;
  if (f && pivot && S.drag && S.dragPose) {
    const g = Arena.poseMap(pivot, poseTriple(S.dragPose));
    ghost = f.placed.map(g);
  }
  if (f && pivot && S.moveMode && (shapeFormed() || S.drag)) {
    const pose = S.dragPose && S.drag ? poseTriple(S.dragPose) : currentPose();
    handle = handleAt(f, pivot, pose);
  }
  let path = null;
  if (S.pathSent && S.frame && S.pathSent.epoch === S.frame.epoch) {
    path = { points: S.pathSent.path, approach: [S.pathSent.from, S.pathSent.start], sent: true };
  } else if (S.path) {
    path = { points: S.path.points, sent: false };
  }
  Arena.draw($("arena").getContext("2d"), S, {
    moved,
    path,
    ghost,
    handle,
    preview: pv,
    connections: S.options.connections,
    formation: S.formation,
    poses: S.frame ? S.frame.poses : [],
    trails: S.trails,
    outline: S.outline,
    ink,
    // While a new drawing is being made, the shape in force steps back.
    past: hasDrawing() && !S.formedInk,
  });
}

// ---------------------------------------------------------------- the shape's pose

// The pose the frames say the shared reference has the shape in: [x, y, turn].
function currentPose() {
  return S.frame && S.frame.reference && S.frame.epoch === S.formationEpoch ? S.frame.reference : [0, 0, 0];
}

function poseTriple(p) { return [p.offset[0], p.offset[1], p.turn]; }

// Where the reference has the placed points now (p -> p').
function movedMap() {
  const f = S.formation;
  if (!f || !f.placed.length) return null;
  const pose = currentPose();
  if (!pose[0] && !pose[1] && !pose[2]) return null;
  return Arena.poseMap(Arena.centroid(f.placed), pose);
}

// The turn handle of the shape at `pose`: beyond its farthest place, in
// the direction of the shape's own "up" (turned with it).
function handleAt(f, pivot, pose) {
  const r = f.placed.reduce((m, q) => Math.max(m, Math.hypot(q[0] - pivot[0], q[1] - pivot[1])), 0);
  const from = [pivot[0] + pose[0], pivot[1] + pose[1]];
  const a = pose[2] + Math.PI / 2;
  return { from, at: [from[0] + (r + HANDLE_M) * Math.cos(a), from[1] + (r + HANDLE_M) * Math.sin(a)] };
}

// Whether the shape in force stands formed (or arrived at its path's
// end): what Go and Move wait for.
function shapeFormed() {
  const st = S.frame ? S.frame.state : "";
  return !!S.formation && S.frame && S.frame.epoch > 0 && (st === "formed" || st === "arrived");
}

function frameLoop() {
  if (S.dirty && S.cfg) {
    S.dirty = false;
    renderArena();
    renderInk();
  }
  requestAnimationFrame(frameLoop);
}

// ---------------------------------------------------------------- words

function robots(n) { return `${n} ${n === 1 ? "robot" : "robots"}`; }

function setStatus(state, text) {
  const el = $("status");
  if (S.play && state !== "error") text = `Frame ${S.play.index + 1} of ${S.frames.length}: ${text}`;
  el.dataset.state = state;
  el.dataset.epoch = String(S.frame ? S.frame.epoch : 0);
  if (el.textContent !== text) el.textContent = text;
}

// Whether the formation in force is this page's drawing.
function own() { return S.frame && S.ownEpoch > 0 && S.frame.epoch === S.ownEpoch; }

function showStatus() {
  updateControls();
  notes();
  if (S.localError) return setStatus("error", S.localError);
  if (S.planning) return setStatus("planning", "Planning the shape\u2026");
  const f = S.frame;
  if (!f) return setStatus("idle", "Connecting to the robots\u2026");
  if (f.epoch < S.awaitEpoch) return setStatus("moving", "Sending the shape to the robots\u2026");
  if (f.epoch > 0 && !own() && f.state !== "error") {
    // A shape from before this page was opened (or from another page):
    // not this visitor's result.
    if (f.state === "moving") return setStatus("moving", "The robots are taking a shape drawn earlier: draw yours, then press Done");
    return setStatus("idle", `${robots(S.cfg.robots)} ready: draw a shape, then press Done`);
  }
  setStatus(f.state, f.text);
}

function setText(id, text, warn) {
  const el = $(id);
  const t = text || "\u00a0";
  if (el.textContent !== t) el.textContent = t;
  el.classList.toggle("warn", !!warn);
}

// The count line (robots used of those there are) and the hint under it.
function notes() {
  if (!S.cfg) return;
  const N = S.cfg.robots;
  const count = $("count"), hintEl = $("hint");
  let c = "", h = "", warn = false, n = 0;
  const f = S.formation;
  if (S.pathMode) {
    h = "Draw one line over the arena: the shape will travel along it. Then press Go.";
  } else if (S.moveMode) {
    h = "Drag the shape with the mouse or a finger; to turn it, Shift-drag, drag the round handle or use two fingers. Press Move again to draw.";
  } else if (S.frame && S.frame.state === "travelling") {
    h = "The shape travels along the blue line. Drawing a new shape stops it and re-forms from where the robots are.";
  } else if (S.frame && S.frame.state === "arrived") {
    h = "Arrived. Draw another path and press Go, press Move to drag the shape, or draw a new shape.";
  } else if (S.path && !S.pathSent && !S.going) {
    h = shapeFormed() ? "Press Go: the shape will travel along the blue line."
      : "Go waits until the shape has formed.";
  } else if (S.formedInk && f && own()) {
    n = f.placed.length;
    c = n === N ? `All ${robots(N)} form your drawing`
      : `${n} of ${robots(N)} form your drawing, ${N - n} spare`;
    const pl = S.placement;
    const turned = pl && Math.abs(pl.rotation_deg) >= 0.5;
    const moved = pl && Math.hypot(pl.translation[0], pl.translation[1]) > 0.05;
    const state = S.frame.state;
    const where = turned ? "moved and turned to where the robots" : "moved to where the robots";
    if (state === "formed" && S.frame.reference) {
      h = "Formed where you put it. Draw a path and press Go, drag it again, or draw a new shape.";
    } else if (state === "formed") {
      h = moved || turned
        ? `Formed. Your drawing (grey) was ${where} stood, so they drove as little as possible. Draw again for a new shape.`
        : "Formed: the robots took your drawing where you drew it. Draw again for a new shape.";
    } else if (state === "stuck") {
      h = "Draw again, or press Done to send the same drawing once more.";
      warn = true;
    } else {
      h = moved || turned
        ? `Your drawing (grey) is ${where} stand, so they drive as little as possible.`
        : "The robots are forming your drawing.";
    }
  } else if (S.kept && S.freshNext) {
    h = `Kept as frame ${S.kept}. Draw the next frame (your next stroke starts a new drawing), or press Play.`;
  } else if (S.joinNext) {
    h = "New Line is on: your next stroke starts with a straight line from the end of the last one.";
  } else if (!hasDrawing()) {
    h = "Draw a shape on the white paper with a pen, a mouse or a finger, then press Done.";
  } else if (S.previewError) {
    h = S.previewError;
    warn = true;
  } else if (S.preview) {
    n = S.preview.targets.length;
    c = n === N ? `Your drawing will use all ${robots(N)}`
      : `Your drawing will use ${n} of ${robots(N)}`;
    h = "The blue dots show where the robots will stand. Press Done to send it to them.";
  } else {
    h = hintEl.textContent;
  }
  count.dataset.targets = String(n);
  count.dataset.robots = String(N);
  setText("count", c);
  setText("hint", h, warn);
  hintEl.dataset.targets = String(S.preview && !S.formedInk ? S.preview.targets.length : 0);
  const moving = S.frame ? S.frame.poses.length : N;
  $("arena").setAttribute("aria-label",
    `The arena seen from above: ${robots(moving)}` + (f ? `, ${f.placed.length} of them in the shape` : ""));
}

// After Done, the same drawing may be sent again only if it did not form.
function resendable() { return own() && (S.frame.state === "stuck" || S.frame.state === "error"); }

function updateControls() {
  const empty = !hasDrawing();
  const playing = !!S.play;
  $("done").disabled = empty || S.planning || playing || (!!S.formedInk && !resendable());
  $("addframe").disabled = empty || playing || S.frames.length >= MAX_FRAMES;
  $("play").disabled = S.frames.length === 0 || (S.planning && !playing);
  $("play").textContent = playing ? "Stop" : "Play";
  $("play").setAttribute("aria-pressed", String(playing));
  $("write").disabled = playing || S.planning;
  $("story").dataset.playing = String(playing ? S.play.index + 1 : 0);
  $("undo").disabled = empty || playing;
  $("clear").disabled = empty || playing;
  $("newline").disabled = S.strokes.length === 0 || !!S.formedInk || playing;
  $("newline").setAttribute("aria-pressed", String(S.joinNext));
  const shape = !!S.formation && !!S.frame && S.frame.epoch > 0;
  $("drawpath").disabled = !shape || playing;
  $("drawpath").setAttribute("aria-pressed", String(S.pathMode));
  $("go").disabled = !S.path || playing || S.going || S.pathMode;
  $("move").disabled = !shape || playing;
  $("move").setAttribute("aria-pressed", String(S.moveMode));
  $("stage").dataset.mode = S.moveMode ? "move" : S.pathMode ? "path" : "draw";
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
    const e = new Error(msg);
    e.status = res.status;
    throw e;
  }
  return data;
}

// The drawing options (the page's, or a frame's) as a query string.
function query(form, options) {
  const o = options || S.options;
  const q = new URLSearchParams({ targets: o.targets });
  if (form) q.set("upright", String(o.upright));
  return q.toString();
}

function takeFormation(d) {
  S.formation = d.formation;
  S.placement = d.placement || null;
  S.outline = d.outline || [];
}

async function loadFormation() {
  try {
    const d = await api("/api/formation");
    takeFormation(d);
    S.formationEpoch = d.epoch;
    S.trails = [];
    S.dirty = true;
    showStatus();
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
    followPlay();
    showStatus();
  });
  es.onerror = () => {
    if (es.readyState === EventSource.CLOSED) {
      if (S.play) stopPlay();
      setStatus("error", "The server stopped: restart it, then reload the page");
    }
  };
}

// ---------------------------------------------------------------- actions

function changed() {
  S.version += 1;
  S.kept = 0;
  S.localError = null;
  S.dirty = true;
  schedulePreview();
  showStatus();
}

function schedulePreview() {
  clearTimeout(S.previewTimer);
  S.previewSeq += 1;
  S.previewError = null;
  if (!hasDrawing()) {
    S.previewPending = false;
    S.preview = null;
    return;
  }
  S.previewPending = true;
  S.previewTimer = setTimeout(preview, 250);
}

async function preview() {
  const seq = ++S.previewSeq;
  try {
    const png = await drawingPng();
    const p = await api("/api/preview?" + query(false), png);
    if (seq !== S.previewSeq) return;
    S.preview = p;
    S.previewError = null;
  } catch (e) {
    if (seq !== S.previewSeq) return;
    S.preview = null;
    S.previewError = e.message;
  }
  S.previewPending = false;
  S.dirty = true;
  showStatus();
}

// Sends `drawing` ({png, options, strokes, base}) to the swarm as Done
// does: the robots re-form from where they stand, and the paper shows it,
// faint, where they form it. Answers the new formation's epoch; throws the
// server's refusal.
async function formDrawing(drawing) {
  const r = await api("/api/form?" + query(true, drawing.options), drawing.png);
  S.awaitEpoch = r.epoch;
  S.ownEpoch = r.epoch;
  takeFormation(r);
  S.formationEpoch = r.epoch;
  S.strokes = copyStrokes(drawing.strokes);
  S.base = drawing.base;
  S.formedInk = copyStrokes(drawing.strokes);
  S.formedBase = drawing.base;
  S.freshNext = true;
  S.joinNext = false;
  S.kept = 0;
  S.trails = [];
  // A new shape: the path and the drag were the old one's.
  S.path = null;
  S.pathSent = null;
  S.pathMode = false;
  S.moveMode = false;
  S.drag = null;
  S.dragPose = null;
  S.dragWant = null;
  if (S.study) {
    S.study.drawings += 1;
    $("finish").disabled = false;
  }
  return r.epoch;
}

// The current drawing as a frame or for Done: the PNG and its options.
async function currentDrawing() {
  return {
    png: await drawingPng(),
    options: { upright: S.options.upright, targets: S.options.targets },
    strokes: copyStrokes(S.strokes),
    base: S.base,
  };
}

// Done. One request per drawing: the guard is taken before anything is
// awaited, the button is turned off at once, and a drawing already sent
// (the same version) is not sent again unless it did not form. (The
// double send once reported under load was the browser test counting the
// page's GET /api/formation as a drawing; tests/tests/page/mod.rs says so.)
async function done() {
  if (S.sending || S.planning || S.play || !hasDrawing()) return;
  if (S.formedInk && !resendable()) return;
  if (S.sentVersion === S.version && !resendable()) return;
  const version = S.version;
  S.sending = true;
  S.sendingVersion = version;
  $("done").disabled = true;
  S.planning = true;
  S.localError = null;
  showStatus();
  try {
    await formDrawing(await currentDrawing());
    S.sentVersion = version;
  } catch (e) {
    S.localError = e.message;
  } finally {
    S.sending = false;
    S.planning = false;
  }
  S.dirty = true;
  showStatus();
}

// ---------------------------------------------------------------- text box

// The black pixels of a white image as black on transparent, so that it
// can lie on the paper under the strokes (and faintly on the arena).
function inkMask(bitmap) {
  const c = document.createElement("canvas");
  c.width = bitmap.width;
  c.height = bitmap.height;
  const ctx = c.getContext("2d");
  ctx.drawImage(bitmap, 0, 0);
  const im = ctx.getImageData(0, 0, c.width, c.height);
  const d = im.data;
  for (let i = 0; i < d.length; i += 4) {
    const dark = 255 - Math.round((d[i] + d[i + 1] + d[i + 2]) / 3);
    d[i] = d[i + 1] = d[i + 2] = 0;
    d[i + 3] = dark;
  }
  ctx.putImageData(im, 0, 0);
  return c;
}

// Write: the server sets the text in the bundled font (as `plan --text`),
// and it becomes the drawing, to send with Done or to draw more on.
async function writeText(ev) {
  ev.preventDefault();
  if (S.planning || S.play) return;
  const text = $("text").value;
  S.localError = null;
  S.planning = true;
  showStatus();
  try {
    const headers = { "content-type": "application/json" };
    if (S.study) headers["x-study-token"] = S.study.token;
    const res = await fetch("/api/text", { method: "POST", headers, body: JSON.stringify({ text }) });
    if (!res.ok) {
      let data = null;
      try { data = await res.json(); } catch (_) { data = null; }
      throw new Error(data && data.error ? data.error : `The server answered ${res.status}`);
    }
    const bitmap = await createImageBitmap(await res.blob());
    const img = inkMask(bitmap);
    unform();
    S.strokes = [];
    S.preview = null;
    S.joinNext = false;
    S.base = { img, rect: fitRect(img.width, img.height), text };
    S.planning = false;
    changed();
  } catch (e) {
    S.planning = false;
    S.localError = e.message;
    showStatus();
  }
}

// ---------------------------------------------------------------- storyboard

// Add frame: the drawing as it would be sent, kept as the next frame; the
// next stroke starts the next frame's drawing.
async function addFrame() {
  if (!hasDrawing() || S.play || S.frames.length >= MAX_FRAMES) return;
  S.frames.push(await currentDrawing());
  S.kept = S.frames.length;
  S.freshNext = true;
  S.joinNext = false;
  renderFilmstrip();
  showStatus();
}

// The filmstrip: a small picture of each frame (in the view's
// orientation), its number, a button that takes it out.
function renderFilmstrip(again) {
  const list = $("filmstrip");
  list.textContent = "";
  list.hidden = S.frames.length === 0;
  const small = window.innerWidth <= 600 || window.innerHeight <= 560;
  const [w, h] = Arena.size(S);
  const tall = small ? 40 : 46;
  const view = { cfg: S.cfg, rot: S.rot, scale: tall / (S.rot ? w : h) };
  S.frames.forEach((fr, k) => {
    const li = document.createElement("li");
    if (S.play && S.play.index === k) li.className = "playing";
    const c = document.createElement("canvas");
    c.width = Math.round((S.rot ? h : w) * view.scale);
    c.height = tall;
    c.setAttribute("role", "img");
    c.setAttribute("aria-label", `Frame ${k + 1}`);
    const ctx = c.getContext("2d");
    ctx.fillStyle = "white";
    ctx.fillRect(0, 0, c.width, c.height);
    // Drawn from the frame's strokes and text, not from its PNG: a
    // 7 px line shrunk 20 times would all but vanish.
    const map = (p) => Arena.toPx(view, p);
    if (fr.base) Arena.drawImageIn(ctx, fr.base.img, fr.base.rect, map, 1);
    drawStrokes(ctx, fr.strokes, map, 1.5, "#16181d");
    const num = document.createElement("span");
    num.className = "num";
    num.textContent = String(k + 1);
    const del = document.createElement("button");
    del.type = "button";
    del.textContent = "\u00d7";
    del.title = `Remove frame ${k + 1}`;
    del.setAttribute("aria-label", `Remove frame ${k + 1}`);
    del.disabled = !!S.play;
    del.addEventListener("click", () => removeFrame(k));
    li.append(c, num, del);
    list.appendChild(li);
  });
  // The strip takes room from the arena: fit it again, and draw the
  // pictures again should that turn the view.
  const rot = S.rot;
  resize();
  if (S.rot !== rot && !again) renderFilmstrip(true);
}

function removeFrame(k) {
  if (S.play) return;
  S.frames.splice(k, 1);
  S.kept = 0;
  renderFilmstrip();
  showStatus();
}

// Seconds a formed frame is held (the Hold box; 2 when unreadable).
function holdSeconds() {
  const v = Number($("hold").value);
  return Number.isFinite(v) && v >= 0 ? Math.min(v, 60) : 2;
}

// Play (or Stop): frame 1 is formed, held once the live state says formed
// for its epoch, then frame 2 from where the robots stand, and so on.
function togglePlay() {
  if (S.play) return stopPlay();
  if (S.frames.length === 0 || S.planning) return;
  S.localError = null;
  S.playLog = [];
  S.moveMode = false;
  S.pathMode = false;
  S.play = { index: 0, epoch: 0, phase: "forming", timer: 0 };
  playFrame(S.play);
}

async function playFrame(p) {
  p.phase = "forming";
  p.epoch = 0;
  S.planning = true;
  renderFilmstrip();
  showStatus();
  try {
    const epoch = await formDrawing(S.frames[p.index]);
    if (S.play === p) p.epoch = epoch;
  } catch (e) {
    if (S.play === p) {
      stopPlay();
      S.localError = e.message;
    }
  }
  S.planning = false;
  S.dirty = true;
  followPlay();
  showStatus();
}

// Follows the live state for the frame being formed: formed -> hold, then
// the next frame; not formed (stuck, robots stopped) or another drawing
// sent meanwhile -> the play stops, the status saying why.
function followPlay() {
  const p = S.play, f = S.frame;
  if (!p || p.phase !== "forming" || !p.epoch || !f) return;
  if (f.epoch > p.epoch) {
    stopPlay();
    S.localError = "Another drawing was sent to the robots, so the storyboard stopped: press Play to start it again";
    return;
  }
  if (f.epoch !== p.epoch) return;
  if (f.state === "formed") {
    p.phase = "holding";
    S.playLog.push({ frame: p.index, epoch: p.epoch });
    p.timer = setTimeout(() => nextFrame(p), holdSeconds() * 1000);
  } else if (f.state === "stuck" || f.state === "error") {
    stopPlay(); // the status shows the frame's own message
  }
}

function nextFrame(p) {
  if (S.play !== p) return;
  if (p.index + 1 < S.frames.length) p.index += 1;
  else if ($("loop").checked) p.index = 0;
  else return stopPlay();
  playFrame(p);
}

function stopPlay() {
  if (S.play) clearTimeout(S.play.timer);
  S.play = null;
  renderFilmstrip();
  showStatus();
}

// Back from the formed drawing to editing it where it was drawn.
function unform() {
  S.formedInk = null;
  S.formedBase = null;
  S.freshNext = false;
}

function undo() {
  if (!hasDrawing() || S.play) return;
  unform();
  if (S.strokes.length) S.strokes.pop();
  else S.base = null;
  S.joinNext = false;
  changed();
}

function clearDrawing() {
  unform();
  S.strokes = [];
  S.base = null;
  S.preview = null;
  S.joinNext = false;
  changed();
}

function toggleNewLine() {
  if (S.strokes.length === 0 || S.formedInk) return;
  S.joinNext = !S.joinNext;
  showStatus();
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
  if (ev.pointerType === "mouse" && ev.button !== 0) return;
  if (S.moveMode) return dragDown(ev);
  if (S.pathMode) return pathDown(ev);
  if (S.active || S.planning || S.play) return;
  ev.preventDefault();
  $("ink").setPointerCapture(ev.pointerId);
  if (S.freshNext) {
    // After Done: a new drawing (the robots keep the last shape until Done).
    S.strokes = [];
    S.base = null;
    S.preview = null;
    unform();
  }
  S.kept = 0;
  const stroke = { points: [pointAt(ev)], joined: S.joinNext && S.strokes.length > 0 };
  S.joinNext = false;
  S.strokes.push(stroke);
  S.active = { pointerId: ev.pointerId, stroke };
  S.localError = null;
  S.version += 1;
  S.dirty = true;
  showStatus();
}

function onMove(ev) {
  if (S.drag && S.drag.pointers.has(ev.pointerId)) return dragMove(ev);
  if (S.pathActive === ev.pointerId) {
    const events = ev.getCoalescedEvents ? ev.getCoalescedEvents() : [ev];
    for (const e of (events.length ? events : [ev])) addPoint(S.path, pointAt(e));
    S.dirty = true;
    return;
  }
  if (!S.active || ev.pointerId !== S.active.pointerId) return;
  const events = ev.getCoalescedEvents ? ev.getCoalescedEvents() : [ev];
  for (const e of (events.length ? events : [ev])) addPoint(S.active.stroke, pointAt(e));
  S.version += 1;
  S.dirty = true;
}

function onUp(ev) {
  if (S.drag && S.drag.pointers.has(ev.pointerId)) return dragUp(ev);
  if (S.pathActive === ev.pointerId) {
    addPoint(S.path, pointAt(ev));
    S.pathActive = null;
    S.pathMode = false;
    S.dirty = true;
    showStatus();
    return;
  }
  if (!S.active || ev.pointerId !== S.active.pointerId) return;
  addPoint(S.active.stroke, pointAt(ev));
  S.active = null;
  changed();
}

// ---------------------------------------------------------------- path and Go

function toggleDrawPath() {
  if ($("drawpath").disabled) return;
  S.pathMode = !S.pathMode;
  S.moveMode = false;
  S.localError = null;
  showStatus();
}

// The first point of a new path (it replaces the one drawn before).
function pathDown(ev) {
  if (S.pathActive !== null && S.pathActive !== undefined) return;
  ev.preventDefault();
  $("ink").setPointerCapture(ev.pointerId);
  S.path = { points: [pointAt(ev)] };
  S.pathSent = null;
  S.pathActive = ev.pointerId;
  S.localError = null;
  S.dirty = true;
  showStatus();
}

function speed() {
  const v = Number($("speed").value);
  return Number.isFinite(v) && v > 0 ? v : 0.1;
}

// Go: the formed shape travels along the path (the server plans it from
// where the shape stands and refuses, in words, what cannot be followed).
async function go() {
  if (!S.path || S.going || S.play) return;
  S.going = true;
  S.localError = null;
  showStatus();
  try {
    const body = JSON.stringify({ points: S.path.points, speed: speed() });
    S.pathSent = await api("/api/path", body, true);
    S.moveMode = false;
    S.drag = null;
    S.dragPose = null;
  } catch (e) {
    S.localError = e.message;
  }
  S.going = false;
  S.dirty = true;
  showStatus();
}

// ---------------------------------------------------------------- drag

function toggleMove() {
  if ($("move").disabled) return;
  S.moveMode = !S.moveMode;
  S.pathMode = false;
  S.localError = null;
  S.dirty = true;
  showStatus();
}

function angleOf(a, b) { return Math.atan2(b[1] - a[1], b[0] - a[0]); }

// The hand's pose of the shape from where its pointers are now.
function handPose() {
  const d = S.drag, f = S.formation;
  const pivot = Arena.centroid(f.placed);
  const ids = [...d.pointers.keys()];
  const now = ids.map((id) => d.pointers.get(id));
  const [bx, by, bt] = d.base;
  if (ids.length >= 2) {
    const a0 = d.start.get(ids[0]), b0 = d.start.get(ids[1]);
    const mid0 = [(a0[0] + b0[0]) / 2, (a0[1] + b0[1]) / 2];
    const mid = [(now[0][0] + now[1][0]) / 2, (now[0][1] + now[1][1]) / 2];
    const turn = angleOf(now[0], now[1]) - angleOf(a0, b0);
    return { offset: [bx + mid[0] - mid0[0], by + mid[1] - mid0[1]], turn: bt + turn };
  }
  const p0 = d.start.get(ids[0]), p = now[0];
  if (d.turning) {
    const c = [pivot[0] + bx, pivot[1] + by];
    return { offset: [bx, by], turn: bt + angleOf(c, p) - angleOf(c, p0) };
  }
  return { offset: [bx + p[0] - p0[0], by + p[1] - p0[1]], turn: bt };
}

// A pointer goes down on the arena in Move: it takes the shape (a second
// finger joins: move and turn with two).
function dragDown(ev) {
  if (!shapeFormed() && !S.drag && !(S.dragPose && S.frame && S.frame.state === "moving")) {
    S.localError = "The shape has not formed yet: wait until the status says Formed, then drag it";
    showStatus();
    return;
  }
  ev.preventDefault();
  $("ink").setPointerCapture(ev.pointerId);
  const p = pointAt(ev);
  const f = S.formation;
  if (!f) return;
  const pivot = Arena.centroid(f.placed);
  if (!S.drag) {
    const base = S.dragPose ? poseTriple(S.dragPose) : currentPose().slice();
    const h = handleAt(f, pivot, base);
    const onHandle = Math.hypot(p[0] - h.at[0], p[1] - h.at[1]) < 0.12;
    S.drag = { pointers: new Map(), start: new Map(), base, turning: ev.shiftKey || onHandle };
    S.dragPose = { offset: [base[0], base[1]], turn: base[2] };
  } else {
    // Re-based: the pose so far, from the pointers as they are now.
    const pose = handPose();
    S.drag.base = poseTriple(pose);
    for (const [id, q] of S.drag.pointers) S.drag.start.set(id, q.slice());
  }
  S.drag.pointers.set(ev.pointerId, p);
  S.drag.start.set(ev.pointerId, p.slice());
  S.localError = null;
  S.dirty = true;
  showStatus();
}

function dragMove(ev) {
  S.drag.pointers.set(ev.pointerId, pointAt(ev));
  if (ev.shiftKey && S.drag.pointers.size === 1 && !S.drag.turning) {
    S.drag.base = poseTriple(handPose());
    S.drag.start.set(ev.pointerId, pointAt(ev));
    S.drag.turning = true;
  }
  const pose = handPose();
  S.dragPose = pose;
  sendDrag(pose, false);
  S.dirty = true;
}

function dragUp(ev) {
  const d = S.drag;
  d.pointers.set(ev.pointerId, pointAt(ev));
  const pose = handPose();
  d.pointers.delete(ev.pointerId);
  d.start.delete(ev.pointerId);
  if (d.pointers.size > 0) {
    // One finger lifted: carry on with the other from here.
    d.base = poseTriple(pose);
    for (const [id, q] of d.pointers) d.start.set(id, q.slice());
    d.turning = false;
    return;
  }
  S.drag = null;
  S.dragPose = pose;
  sendDrag(pose, true);
  S.dirty = true;
  showStatus();
}

// Sends the hand's newest pose: one request at a time, at most one every
// DRAG_EVERY_MS; the release always goes out (after the one in flight).
function sendDrag(pose, release) {
  const want = S.dragWant;
  S.dragWant = { pose, release: release || (!!want && want.release) };
  pumpDrag();
}

async function pumpDrag() {
  if (S.dragBusy || !S.dragWant) return;
  const wait = S.dragLastMs + DRAG_EVERY_MS - performance.now();
  if (wait > 0 && !S.dragWant.release) {
    setTimeout(pumpDrag, wait);
    return;
  }
  const { pose, release } = S.dragWant;
  S.dragWant = null;
  S.dragBusy = true;
  S.dragLastMs = performance.now();
  try {
    const r = await api("/api/drag", JSON.stringify({ offset: pose.offset, turn: pose.turn, release }), true);
    S.dragSent += 1;
    // The server keeps it off the walls: show where it really goes.
    if (!S.dragWant) S.dragPose = { offset: r.offset, turn: r.turn };
  } catch (e) {
    S.localError = e.message;
    S.drag = null;
    S.dragWant = null;
  }
  S.dragBusy = false;
  S.dirty = true;
  showStatus();
  pumpDrag();
}

// ---------------------------------------------------------------- study

function saved() {
  try { return JSON.parse(sessionStorage.getItem(STUDY_KEY) || "null"); } catch (_) { return null; }
}

function save(view) {
  if (!S.study) return;
  const prev = saved() || {};
  try {
    sessionStorage.setItem(STUDY_KEY, JSON.stringify({
      token: S.study.token, participant: S.study.participant,
      view: view || prev.view || "draw", answers: answers(),
    }));
  } catch (_) { /* private mode: a reload starts afresh */ }
}

function show(id) {
  for (const s of ["intro", "draw", "survey", "thanks"]) $(s).hidden = s !== id;
  document.body.classList.toggle("drawing", id === "draw");
  if (S.study && id !== "intro") save(id);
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

// "No answer yet: statement 4" / "statements 4 and 7" / "statements 1, 2 and 3".
function missingText(list) {
  if (list.length === 0) return "";
  const names = list.length === 1 ? String(list[0])
    : list.slice(0, -1).join(", ") + " and " + list[list.length - 1];
  return `No answer yet: statement${list.length === 1 ? "" : "s"} ${names}`;
}

function surveyChanged() {
  const missing = answers().map((a, k) => (a === 0 ? k + 1 : 0)).filter((k) => k > 0);
  $("submit-sus").disabled = missing.length > 0;
  setText("sus-missing", missingText(missing), true);
  save();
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

// After a reload: the tab's participant, if the server still knows them.
async function resumeParticipant() {
  const s = saved();
  if (!s || !s.token) return false;
  S.study = { token: s.token, participant: s.participant, drawings: 0 };
  try {
    const r = await api("/api/study/participant");
    S.study.participant = r.participant;
    S.study.drawings = r.drawings;
    $("finish").disabled = r.drawings === 0;
    (s.answers || []).forEach((a, k) => {
      const input = $(`sus-${k + 1}-${a}`);
      if (input) input.checked = true;
    });
    surveyChanged();
    if (r.answered) {
      $("thanks-text").textContent = `Your answers are saved (participant ${r.participant}, ${r.drawings} drawings).`;
      show("thanks");
    } else {
      show(s.view === "survey" ? "survey" : "draw");
    }
    return true;
  } catch (_) {
    // The server was restarted: this token means nothing any more.
    S.study = null;
    try { sessionStorage.removeItem(STUDY_KEY); } catch (_) { /* nothing kept */ }
    return false;
  }
}

async function sendAnswers(ev) {
  ev.preventDefault();
  $("sus-error").textContent = "";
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
  try { sessionStorage.removeItem(STUDY_KEY); } catch (_) { /* nothing kept */ }
  $("sus").reset();
  surveyChanged();
  $("sus-error").textContent = "";
  show("intro");
}

// ---------------------------------------------------------------- start

async function main() {
  S.cfg = await api("/api/config");
  // The options may be set in the address: /?upright=false&targets=corners.
  const url = new URLSearchParams(location.search);
  if (url.get("upright") === "false") S.options.upright = false;
  if (["corners", "strokes"].includes(url.get("targets"))) S.options.targets = url.get("targets");
  $("upright").checked = S.options.upright;
  $("upright").addEventListener("change", () => { S.options.upright = $("upright").checked; });
  $("connections").checked = S.options.connections;
  $("connections").addEventListener("change", () => {
    S.options.connections = $("connections").checked;
    S.dirty = true;
  });
  const ink = $("ink");
  ink.addEventListener("pointerdown", onDown);
  ink.addEventListener("pointermove", onMove);
  ink.addEventListener("pointerup", onUp);
  ink.addEventListener("pointercancel", onUp);
  $("newline").addEventListener("click", toggleNewLine);
  $("undo").addEventListener("click", undo);
  $("clear").addEventListener("click", clearDrawing);
  $("done").addEventListener("click", done);
  $("textbox").addEventListener("submit", writeText);
  $("addframe").addEventListener("click", addFrame);
  $("play").addEventListener("click", togglePlay);
  $("drawpath").addEventListener("click", toggleDrawPath);
  $("go").addEventListener("click", go);
  $("move").addEventListener("click", toggleMove);
  window.addEventListener("resize", () => renderFilmstrip()); // it fits the arena too
  if (S.cfg.study) {
    buildSurvey();
    surveyChanged();
    $("finish-row").hidden = false;
    $("start").addEventListener("click", startParticipant);
    $("finish").addEventListener("click", () => show("survey"));
    $("sus").addEventListener("change", surveyChanged);
    $("sus").addEventListener("submit", sendAnswers);
    $("next").addEventListener("click", nextParticipant);
    if (!(await resumeParticipant())) show("intro");
  } else {
    show("draw");
  }
  resize();
  showStatus();
  connect();
  requestAnimationFrame(frameLoop);
}

main().catch((e) => setStatus("error", `The page could not start: ${e.message}`));
