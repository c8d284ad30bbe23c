// The arena seen from above, drawn on a canvas: shared by the live sketch
// page (app.js) and the replay page (replay.js), so a recording replays
// with the very drawing the live view uses. Plain JS, no framework.
//
// A `view` is {cfg: {arena: [w, h], margin, robot_diameter_m}, rot, scale}:
// the arena's size, whether it is drawn a quarter turn (phones held
// upright) and CSS pixels per metre. A `scene` is what to draw (see draw).
"use strict";

const Arena = (() => {
  const PALETTE = ["#1f77b4", "#d62728", "#2c8c2c", "#9467bd", "#8c564b", "#c85200",
    "#1782a0", "#787814", "#be3c96"];
  const SPARE = "#a5a5a5";
  const STOPPED = "#282828";
  const INK_WIDTH_M = 0.0175; // stroke width, metres (about 7 px in the upload)
  const TOLERANCE_M = 0.025;  // the paper's convergence tolerance per edge
  const FAINT_INK = "rgba(22,24,29,0.2)";

  function size(v) { return v.cfg ? v.cfg.arena : [3.2, 2.0]; }
  function inner(v) {
    const [w, h] = size(v);
    const m = v.cfg ? v.cfg.margin : 0.2;
    return { x0: -w / 2 + m, x1: w / 2 - m, y0: -h / 2 + m, y1: h / 2 - m };
  }
  // Arena metres (y up) to canvas pixels. Turned (v.rot), the arena's up
  // points right on the screen and its right points down: a quarter turn
  // clockwise, never a mirror image.
  function toPx(v, p) {
    const [w, h] = size(v);
    if (v.rot) return [(p[1] + h / 2) * v.scale, (p[0] + w / 2) * v.scale];
    return [(p[0] + w / 2) * v.scale, (h / 2 - p[1]) * v.scale];
  }
  // Canvas pixels to arena metres, kept inside the drawable rectangle.
  function toMetres(v, cx, cy) {
    const [w, h] = size(v);
    const b = inner(v);
    const mx = v.rot ? cy / v.scale - w / 2 : cx / v.scale - w / 2;
    const my = v.rot ? cx / v.scale - h / 2 : h / 2 - cy / v.scale;
    return [Math.min(b.x1, Math.max(b.x0, mx)), Math.min(b.y1, Math.max(b.y0, my))];
  }

  // Fits the arena into `box` (an element), turned when that gives it
  // clearly more room (a phone held upright), sizes `stage` and the
  // `canvases` to it; false when the box has no room yet.
  function fit(v, box, stage, canvases) {
    const bw = box.clientWidth, bh = box.clientHeight;
    if (bw < 10 || bh < 10) return false;
    const [w, h] = size(v);
    const flat = Math.min(bw / w, bh / h), turned = Math.min(bw / h, bh / w);
    v.rot = turned > 1.2 * flat;
    v.scale = v.rot ? turned : flat;
    const cssW = Math.floor((v.rot ? h : w) * v.scale);
    const cssH = Math.floor((v.rot ? w : h) * v.scale);
    stage.style.width = cssW + "px";
    stage.style.height = cssH + "px";
    stage.dataset.turned = String(v.rot);
    const dpr = window.devicePixelRatio || 1;
    for (const c of canvases) {
      c.width = Math.round(cssW * dpr);
      c.height = Math.round(cssH * dpr);
      c.getContext("2d").setTransform(dpr, 0, 0, dpr, 0, 0);
    }
    return true;
  }

  // A placement {rotation_deg, translation} as a function on arena
  // points: p -> R p + t.
  function placementMap(pl) {
    const a = pl.rotation_deg * Math.PI / 180, c = Math.cos(a), s = Math.sin(a);
    const [tx, ty] = pl.translation;
    return (p) => [c * p[0] - s * p[1] + tx, s * p[0] + c * p[1] + ty];
  }

  // The centroid of the placed shape (the point a moved shape turns about).
  function centroid(points) {
    let x = 0, y = 0;
    for (const p of points) { x += p[0]; y += p[1]; }
    const n = Math.max(1, points.length);
    return [x / n, y / n];
  }

  // A pose of the shape [x, y, turn] (its offset and turn about the
  // placed centroid `pivot`, as a frame's `reference`) as a function on
  // arena points: p -> pivot + offset + R(turn) (p - pivot).
  function poseMap(pivot, pose) {
    const [ox, oy, a] = pose, c = Math.cos(a), s = Math.sin(a);
    return (p) => {
      const dx = p[0] - pivot[0], dy = p[1] - pivot[1];
      return [pivot[0] + ox + c * dx - s * dy, pivot[1] + oy + s * dx + c * dy];
    };
  }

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

  function drawStrokes(ctx, strokes, map, width, colour) {
    ctx.lineCap = "round";
    ctx.lineJoin = "round";
    ctx.lineWidth = width;
    ctx.strokeStyle = colour;
    strokes.forEach((s, i) => tracePath(ctx, s, strokes[i - 1], map));
  }

  // Ink given as points (a recorded sketch's dark pixels): one path of
  // discs, filled once, so overlapping discs read as one even stroke.
  function drawDots(ctx, dots, map, radius, colour) {
    ctx.beginPath();
    for (const d of dots) {
      const [x, y] = map(d);
      ctx.moveTo(x + radius, y);
      ctx.arc(x, y, radius, 0, 2 * Math.PI);
    }
    ctx.fillStyle = colour;
    ctx.fill();
  }

  // An image (the text box's ink, black on transparent) drawn over the
  // arena rectangle `rect` ({x0, x1, y0, y1}, metres; the image's top on
  // y1), each corner sent through `map` (metres -> canvas pixels). Any map
  // that is affine (the view, turned or not, after a placement) works.
  function drawImageIn(ctx, img, rect, map, alpha) {
    const p0 = map([rect.x0, rect.y1]), pu = map([rect.x1, rect.y1]), pv = map([rect.x0, rect.y0]);
    const w = img.width, h = img.height;
    ctx.save();
    ctx.globalAlpha = alpha;
    ctx.transform((pu[0] - p0[0]) / w, (pu[1] - p0[1]) / w, (pv[0] - p0[0]) / h, (pv[1] - p0[1]) / h, p0[0], p0[1]);
    ctx.drawImage(img, 0, 0);
    ctx.restore();
  }

  function disc(ctx, v, p, r, fill, stroke) {
    const [x, y] = toPx(v, p);
    ctx.beginPath();
    ctx.arc(x, y, r * v.scale, 0, 2 * Math.PI);
    if (fill) { ctx.fillStyle = fill; ctx.fill(); }
    if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
  }

  function line(ctx, v, a, b) {
    const pa = toPx(v, a), pb = toPx(v, b);
    ctx.beginPath();
    ctx.moveTo(pa[0], pa[1]);
    ctx.lineTo(pb[0], pb[1]);
    ctx.stroke();
  }

  // Draws `scene` on the canvas of `ctx`:
  //   preview     {targets, edges}: where the robots would stand (blue dots)
  //   connections whether to draw the rigid graph
  //   formation   the formation in force ({targets, placed, edges,
  //               robot_for_target}) or null
  //   poses       [x, y, theta] of every robot
  //   trails      each robot's path, [[x, y], ...]
  //   outline     [i, j] target pairs the drawing's strokes join
  //   ink         {strokes | dots, image, map}: the drawing, faint, where the
  //               swarm forms it (map: drawing metres -> arena metres)
  //   past        the shape in force steps back (a new drawing is made)
  //   stopped     robots whose agent is gone: black, with a white cross
  //   moved       (p -> p) where the shape's reference has its places now
  //               (after Go or a drag; the rings and the ink go with it)
  //   path        {points, approach, sent}: a path for the shape to travel
  //               (dashed while drawn, solid once sent; approach: the
  //               straight way from the shape to its start, dotted)
  //   ghost       [[x, y], ...] where a drag puts the shape's places
  //   handle      {at, from}: the turn handle of Move (a disc at `at`
  //               joined to the shape's centre `from`)
  function draw(ctx, v, scene) {
    const c = ctx.canvas;
    ctx.clearRect(0, 0, c.width, c.height);
    ctx.fillStyle = "#e9ecf1";
    ctx.fillRect(0, 0, c.width, c.height);
    const b = inner(v);
    const p0 = toPx(v, [b.x0, b.y1]), p1 = toPx(v, [b.x1, b.y0]);
    ctx.fillStyle = "white";
    ctx.fillRect(Math.min(p0[0], p1[0]), Math.min(p0[1], p1[1]),
      Math.abs(p1[0] - p0[0]), Math.abs(p1[1] - p0[1]));
    const r = (v.cfg ? v.cfg.robot_diameter_m : 0.11) / 2;

    const pv = scene.preview;
    if (pv) {
      if (scene.connections) {
        ctx.lineWidth = 1;
        ctx.strokeStyle = "rgba(31,111,209,0.3)";
        for (const [i, j] of pv.edges) line(ctx, v, pv.targets[i], pv.targets[j]);
      }
      for (const q of pv.targets) disc(ctx, v, q, r * 0.75, "rgba(31,111,209,0.6)");
    }

    const f = scene.formation;
    const poses = scene.poses || [];
    const ink = scene.ink;
    const moved = scene.moved || ((p) => p);
    if (ink) {
      const map = (p) => toPx(v, moved(ink.map(p)));
      if (ink.strokes) drawStrokes(ctx, ink.strokes, map, Math.max(2, INK_WIDTH_M * v.scale), FAINT_INK);
      if (ink.image) drawImageIn(ctx, ink.image.img, ink.image.rect, map, 0.2);
      if (ink.dots) drawDots(ctx, ink.dots, map, Math.max(1, INK_WIDTH_M * v.scale / 2), FAINT_INK);
    }
    if (f) {
      // Where each robot of the shape is sent.
      ctx.lineWidth = 1.5;
      f.placed.forEach((q, i) => disc(ctx, v, moved(q), r, null, PALETTE[i % PALETTE.length] + "77"));
    }
    const path = scene.path;
    if (path && path.points.length) {
      ctx.save();
      ctx.lineCap = "round";
      ctx.lineJoin = "round";
      ctx.strokeStyle = "rgba(31,111,209,0.85)";
      if (path.approach) {
        ctx.lineWidth = 2;
        ctx.setLineDash([2, 6]);
        line(ctx, v, path.approach[0], path.approach[1]);
      }
      ctx.lineWidth = Math.max(3, 0.02 * v.scale);
      ctx.setLineDash(path.sent ? [] : [10, 7]);
      ctx.beginPath();
      path.points.forEach((p, n) => {
        const [x, y] = toPx(v, p);
        if (n === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      if (path.points.length === 1) {
        const [x, y] = toPx(v, path.points[0]);
        ctx.lineTo(x + 0.01, y);
      }
      ctx.stroke();
      // An arrowhead at its end: the way the shape goes.
      const n = path.points.length;
      if (n >= 2) {
        const a = toPx(v, path.points[Math.max(0, n - 4)]), b = toPx(v, path.points[n - 1]);
        const ang = Math.atan2(b[1] - a[1], b[0] - a[0]), e = 12;
        ctx.setLineDash([]);
        ctx.beginPath();
        ctx.moveTo(b[0] - e * Math.cos(ang - 0.45), b[1] - e * Math.sin(ang - 0.45));
        ctx.lineTo(b[0], b[1]);
        ctx.lineTo(b[0] - e * Math.cos(ang + 0.45), b[1] - e * Math.sin(ang + 0.45));
        ctx.stroke();
      }
      ctx.restore();
    }
    if (scene.ghost) {
      ctx.save();
      ctx.lineWidth = 1.5;
      ctx.setLineDash([4, 3]);
      for (const q of scene.ghost) disc(ctx, v, q, r, "rgba(31,111,209,0.12)", "rgba(31,111,209,0.8)");
      ctx.restore();
    }
    if (scene.handle) {
      ctx.save();
      ctx.strokeStyle = "rgba(31,111,209,0.8)";
      ctx.lineWidth = 2;
      line(ctx, v, scene.handle.from, scene.handle.at);
      disc(ctx, v, scene.handle.at, 0.05, "#1f6fd1", "white");
      const [x, y] = toPx(v, scene.handle.at);
      ctx.strokeStyle = "white";
      ctx.beginPath();
      ctx.arc(x, y, 0.025 * v.scale, -2.4, 1.2);
      ctx.stroke();
      ctx.restore();
    }
    // Paths.
    ctx.lineWidth = 2;
    (scene.trails || []).forEach((trail, k) => {
      if (!trail || trail.length < 2) return;
      const i = f ? f.robot_for_target.indexOf(k) : -1;
      ctx.strokeStyle = i >= 0 ? PALETTE[i % PALETTE.length] + "55" : "rgba(150,150,150,0.3)";
      ctx.beginPath();
      trail.forEach((p, n) => {
        const [x, y] = toPx(v, p);
        if (n === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      });
      ctx.stroke();
    });
    if (f && poses.length) {
      const at = (i) => poses[f.robot_for_target[i]];
      const held = (a, b2, d) => Math.abs(Math.hypot(a[0] - b2[0], a[1] - b2[1]) - d) <= TOLERANCE_M;
      // The rigid graph that holds the shape, on request.
      if (scene.connections) {
        ctx.lineWidth = 1.5;
        ctx.setLineDash([6, 4]);
        for (const [i, j, d] of f.edges) {
          const a = at(i), b2 = at(j);
          if (!a || !b2) continue;
          ctx.strokeStyle = held(a, b2, d) ? "rgba(33,122,33,0.7)" : "rgba(200,120,40,0.7)";
          line(ctx, v, a, b2);
        }
        ctx.setLineDash([]);
      }
      // The shape's outline between its robots: green once a link holds
      // the length it has in the drawing.
      const length = new Map();
      for (const [i, j, d] of f.edges) length.set(i + "," + j, d);
      ctx.lineWidth = Math.max(3, 0.025 * v.scale);
      ctx.lineCap = "round";
      for (const [i, j] of scene.outline || []) {
        const a = at(i), b2 = at(j);
        if (!a || !b2) continue;
        const qi = f.targets[i], qj = f.targets[j];
        const d = length.get(i + "," + j) ?? Math.hypot(qi[0] - qj[0], qi[1] - qj[1]);
        ctx.strokeStyle = scene.past ? "rgba(61,74,92,0.25)" : held(a, b2, d) ? "#217a21" : "#3d4a5c";
        line(ctx, v, a, b2);
      }
    }
    // Robots: discs with a heading tick; stopped ones black with a cross.
    const stopped = new Set(scene.stopped || []);
    poses.forEach((p, k) => {
      const i = f ? f.robot_for_target.indexOf(k) : -1;
      const dead = stopped.has(k);
      const colour = dead ? STOPPED : i >= 0 ? PALETTE[i % PALETTE.length] : SPARE;
      ctx.lineWidth = 1;
      disc(ctx, v, p, r, colour, "#20232a");
      if (dead) {
        const [x, y] = toPx(v, p), e = 0.55 * r * v.scale;
        ctx.lineWidth = 2;
        ctx.strokeStyle = "white";
        ctx.beginPath();
        ctx.moveTo(x - e, y - e); ctx.lineTo(x + e, y + e);
        ctx.moveTo(x - e, y + e); ctx.lineTo(x + e, y - e);
        ctx.stroke();
        return;
      }
      ctx.lineWidth = 3;
      ctx.strokeStyle = "#20232a";
      line(ctx, v, [p[0], p[1]], [p[0] + 1.6 * r * Math.cos(p[2]), p[1] + 1.6 * r * Math.sin(p[2])]);
    });
  }

  return { PALETTE, SPARE, STOPPED, INK_WIDTH_M, TOLERANCE_M, size, inner, toPx, toMetres, fit,
    placementMap, centroid, poseMap, drawStrokes, drawImageIn, draw };
})();
