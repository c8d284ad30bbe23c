// The replay page: a recorded run (`coordinator replay RUN.mcap`) played
// back with the live page's drawing (arena.js): play and pause, speed,
// a time scrubber with the faults and new formations marked, the report
// and the run's events beside it. Everything comes from /api/replay once;
// playing needs the server no more.
"use strict";

const $ = (id) => document.getElementById(id);
// How many points a trail keeps at most (a longer one is thinned).
const TRAIL_POINTS = 400;

const R = {
  cfg: null,          // /api/config: arena, margin, robot size, the file's name
  data: null,         // /api/replay
  rot: false,         // the arena drawn a quarter turn (see arena.js)
  scale: 1,
  t: 0,               // the time shown, simulated seconds
  playing: false,
  speed: 1,
  lastMs: 0,          // the animation clock at the last frame
  options: { connections: false },
  maps: [],           // each epoch's placement as a function
  dirty: true,
  drawn: null,        // what was last drawn: {step, t, epoch, poses, stopped}
};
// What the tests read.
window.__replay = R;

function span() {
  const ts = R.data.times;
  return [ts[0], ts[ts.length - 1]];
}

// The last step at or before `t` (the first when `t` is before it).
function stepAt(t) {
  const ts = R.data.times;
  let lo = 0, hi = ts.length; // first index with ts > t
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t + 1e-9) lo = mid + 1; else hi = mid;
  }
  return Math.max(0, lo - 1);
}

// The index of the formation in force at `step`, -1 before the first.
function epochAt(step) {
  let k = -1;
  R.data.epochs.forEach((e, i) => { if (e.from_step <= step) k = i; });
  return k;
}

function posesAt(step) {
  const flat = R.data.poses[step], out = [];
  for (let k = 0; k + 2 < flat.length; k += 3) out.push([flat[k], flat[k + 1], flat[k + 2]]);
  return out;
}

// Each robot's path from the formation's start to `step`, as the live
// page keeps it (its trails start again with every formation).
function trails(from, step) {
  const n = R.data.robots, out = [];
  for (let k = 0; k < n; k++) out.push([]);
  const every = Math.max(1, Math.ceil((step - from + 1) / TRAIL_POINTS));
  for (let s = from; s <= step; s += every) {
    const flat = R.data.poses[s];
    for (let k = 0; k < n; k++) out[k].push([flat[3 * k], flat[3 * k + 1]]);
  }
  const last = R.data.poses[step];
  for (let k = 0; k < n; k++) out[k].push([last[3 * k], last[3 * k + 1]]);
  return out;
}

function fmt(t) { return t.toFixed(2) + " s"; }

// ---------------------------------------------------------------- drawing

function resize() {
  if (Arena.fit(R, $("stage-box"), $("stage"), [$("arena")])) R.dirty = true;
}

function render() {
  const step = stepAt(R.t);
  const k = epochAt(step);
  const e = k >= 0 ? R.data.epochs[k] : null;
  const poses = posesAt(step);
  const ink = e && e.placement && R.data.ink.length ? { dots: R.data.ink, map: R.maps[k] } : null;
  Arena.draw($("arena").getContext("2d"), R, {
    preview: null,
    connections: R.options.connections,
    formation: e ? e.formation : null,
    poses,
    trails: trails(e ? Math.min(e.from_step, step) : 0, step),
    outline: e ? e.outline : [],
    ink,
    past: false,
    stopped: e ? e.stopped : [],
  });
  R.drawn = { step, t: R.data.times[step], epoch: e ? e.epoch : 0, poses, stopped: e ? e.stopped.slice() : [] };
  showTime(step, e);
}

// The status line, the clock, the scrubber and the events list at `step`.
function showTime(step, e) {
  const [, t1] = span();
  const t = R.data.times[step];
  const st = $("status");
  st.dataset.state = R.playing ? "playing" : R.t >= t1 ? "ended" : "paused";
  st.dataset.step = String(step);
  st.dataset.t = String(t);
  st.dataset.epoch = String(e ? e.epoch : 0);
  let text = `t = ${fmt(t)}: `;
  if (e) {
    const f = e.formation, parked = f.parking.length, stopped = e.stopped.length;
    text += `formation ${e.epoch}, ${f.robot_for_target.length} robots in the shape`;
    if (parked) text += `, ${parked} parked`;
    if (stopped) text += `, ${stopped} stopped`;
  } else {
    text += "before the first formation";
  }
  const last = R.data.events.filter((ev) => ev.time_s <= t + 1e-9 && ev.kind !== "formation").pop();
  if (last) text += ` \u2014 ${last.text}`;
  if (st.textContent !== text) st.textContent = text;
  $("clock").textContent = `${fmt(t)} / ${fmt(t1)}`;
  const scrub = $("scrub");
  if (document.activeElement !== scrub || R.playing) scrub.value = String(R.t);
  scrub.setAttribute("aria-valuetext", fmt(t));
  document.querySelectorAll("#events li").forEach((li) => {
    li.classList.toggle("future", Number(li.dataset.t) > t + 1e-9);
  });
  $("play").textContent = R.playing ? "Pause" : "Play";
  $("play").setAttribute("aria-label", R.playing ? "Pause" : "Play");
}

function loop(ms) {
  if (R.playing) {
    const [, t1] = span();
    R.t = Math.min(t1, R.t + ((ms - R.lastMs) / 1000) * R.speed);
    if (R.t >= t1) R.playing = false;
    R.dirty = true;
  }
  R.lastMs = ms;
  if (R.dirty && R.data) {
    R.dirty = false;
    render();
  }
  requestAnimationFrame(loop);
}

// ---------------------------------------------------------------- controls

function seek(t) {
  const [t0, t1] = span();
  R.t = Math.min(t1, Math.max(t0, t));
  R.dirty = true;
}

function togglePlay() {
  const [t0, t1] = span();
  if (!R.playing && R.t >= t1) R.t = t0; // from the start again
  R.playing = !R.playing;
  R.lastMs = performance.now();
  R.dirty = true;
}

// The faults and the formations after the first as marks on the
// scrubber: buttons that jump to their moment (and pause there).
function buildMarks() {
  const [t0, t1] = span();
  const box = $("marks");
  box.textContent = "";
  const where = (t) => `${(100 * (t - t0)) / Math.max(1e-9, t1 - t0)}%`;
  const add = (t, cls, label) => {
    const b = document.createElement("button");
    b.className = `mark ${cls}`;
    b.style.left = where(Math.min(t1, Math.max(t0, t)));
    b.dataset.t = String(t);
    b.title = `${fmt(t)}: ${label}`;
    b.setAttribute("aria-label", b.title);
    b.addEventListener("click", () => { R.playing = false; seek(t); });
    box.appendChild(b);
  };
  R.data.epochs.forEach((e, i) => {
    if (i > 0) add(R.data.times[Math.min(e.from_step, R.data.times.length - 1)], "epoch", `formation ${e.epoch}`);
  });
  for (const ev of R.data.events) if (ev.kind === "fault") add(ev.time_s, "fault", ev.text);
}

// The report's main figures, in words.
function buildReport() {
  const dl = $("report");
  dl.textContent = "";
  const row = (k, v) => {
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = k;
    dd.textContent = v;
    dl.append(dt, dd);
  };
  const r = R.data.report;
  if (!r) {
    row("Report", R.data.cut_short
      ? "none: the recording was cut short before the run ended"
      : "none in the recording");
  } else {
    const num = (v, d, unit) => (typeof v === "number" ? v.toFixed(d) + (unit || "") : "\u2013");
    row("Formed", r.converged ? "yes" : "no");
    row("Robots", `${r.robots ?? R.data.robots}` + (r.targets !== undefined ? `, ${r.targets} targets` : ""));
    row("Simulated time", num(r.sim_time_s, 2, " s"));
    row("Steps", `${r.steps ?? "\u2013"}`);
    row("Worst edge error", num(r.max_edge_error_m, 3, " m"));
    row("Turned", num(r.rotation_deg, 1, "\u00b0"));
    row("Shifted", num(Array.isArray(r.translation_m) ? Math.hypot(...r.translation_m) : r.translation_m, 3, " m"));
    row("Mirrored", r.reflected ? "yes" : "no");
    row("Contacts", `${r.contacts ?? "\u2013"}`);
    row("Faults", `${Array.isArray(r.faults) ? r.faults.length : 0}`);
  }
  if (R.data.version) row("Program", R.data.version);
  row("Recording", R.cfg.recording);
}

function buildEvents() {
  const ol = $("events");
  ol.textContent = "";
  for (const ev of R.data.events) {
    const li = document.createElement("li");
    li.dataset.t = String(ev.time_s);
    li.className = `ev ${ev.kind}`;
    const b = document.createElement("button");
    b.textContent = `${fmt(ev.time_s)}  ${ev.text}`;
    b.addEventListener("click", () => { R.playing = false; seek(ev.time_s); });
    li.appendChild(b);
    ol.appendChild(li);
  }
}

async function get(path) {
  const res = await fetch(path);
  if (!res.ok) throw new Error(`the server answered ${res.status} to ${path}`);
  return res.json();
}

async function main() {
  R.cfg = await get("/api/config");
  R.data = await get("/api/replay");
  R.maps = R.data.epochs.map((e) => (e.placement ? Arena.placementMap(e.placement) : null));
  $("title").textContent = `Replay of ${R.cfg.recording.split("/").pop()}`;
  document.title = `Replay of ${R.cfg.recording.split("/").pop()}`;
  const [t0, t1] = span();
  const scrub = $("scrub");
  scrub.min = String(t0);
  scrub.max = String(t1);
  scrub.disabled = false;
  scrub.addEventListener("input", () => { seek(Number(scrub.value)); });
  $("play").disabled = false;
  $("play").addEventListener("click", togglePlay);
  $("speed").addEventListener("change", () => { R.speed = Number($("speed").value); });
  $("connections").addEventListener("change", () => {
    R.options.connections = $("connections").checked;
    R.dirty = true;
  });
  document.addEventListener("keydown", (ev) => {
    if (ev.key === " " && ev.target === document.body) { ev.preventDefault(); togglePlay(); }
  });
  window.addEventListener("resize", resize);
  R.t = t0;
  buildMarks();
  buildReport();
  buildEvents();
  resize();
  requestAnimationFrame(loop);
}

main().catch((e) => {
  const st = $("status");
  st.dataset.state = "error";
  st.textContent = `The replay could not start: ${e.message}`;
});
