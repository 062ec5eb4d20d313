// A matplotlib figure you can turn (quatcourse.explorer.Turnable).
//
// Two layers. Below, the kernel's picture of the figure, drawn by matplotlib's WebAgg core: it
// sends PNGs of the box of pixels that changed, with the box's top-left corner (the first is
// the whole figure), each decoded off the page's main thread (createImageBitmap) and painted in
// the order they came; they are counted in el.dataset.pictures. Above, on a second canvas, the
// 3-D axes the browser can draw itself (model "scenes": quatcourse.explorer.live_axes): the
// kernel's picture leaves them out, and they are drawn here as mplot3d draws them (its
// projection, panes, grid, axis lines, ticks and labels, then the artists far to near), so a
// drag turns them at the page's frame rate. Frames drawn are counted in el.dataset.frames.
//
// A drag on a drawn-here axes turns its camera like matplotlib's "azel" mouse rotation (left
// button; the right button zooms). A drag anywhere else goes to the kernel as WebAgg's
// button_press / motion_notify / button_release, in figure pixels from the top left, with at
// most MOVES_IN_FLIGHT moves on their way at a time (the kernel answers each with "moved"); a
// newer position replaces one still waiting, so a slow kernel makes that drag coarser, never
// late, and nothing piles up in the page. The first picture tells Python the figure is drawn,
// so it empties the PNG that stood in for it.
const MOVES_IN_FLIGHT = 2;
// mplot3d's cube corners and the two parallel planes of each axis (axis3d.Axis._PLANES).
const CORNERS = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]];
const PLANES = [[0, 3, 7, 4], [1, 2, 6, 5], [0, 1, 5, 4], [3, 2, 6, 7], [0, 1, 2, 3], [4, 5, 6, 7]];
// Per axis: the coordinate its ticks point along, and the order of the others (_AXINFO).
const TICKDIR = [1, 0, 0];
const JUGGLED = [[1, 0, 2], [0, 1, 2], [0, 2, 1]];
const ALIGN = { left: "left", center: "center", right: "right" };
const BASELINE = { top: "top", bottom: "bottom", center: "middle", baseline: "alphabetic",
                   center_baseline: "middle" };

function modifiers(e) {
  return [["ctrl", e.ctrlKey], ["alt", e.altKey], ["shift", e.shiftKey]]
    .filter(([, held]) => held).map(([name]) => name);
}

const rgba = ([r, g, b, a]) => `rgba(${Math.round(255 * r)}, ${Math.round(255 * g)}, ${Math.round(255 * b)}, ${a})`;
const radians = (degrees) => degrees * Math.PI / 180;
const normAngle = (a) => ((a + 180) % 360 + 360) % 360 - 180;
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => { const n = Math.hypot(...a); return a.map((c) => c / n); };
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];

function matmul(a, b) {
  return a.map((row) => b[0].map((_, j) => row.reduce((s, v, k) => s + v * b[k][j], 0)));
}

// Axes3D.get_proj for a vertical z axis: data -> (x, y, depth), x and y in the axes' 2-D
// data coordinates (its viewLim), depth larger further away.
function projection(live) {
  const [elev, azim, roll] = live.view;
  const { aspect, dist, focal_length: focal } = live.scene;
  const d = live.limits.map(([lo, hi], i) => (hi - lo) / aspect[i]);
  const world = [[1 / d[0], 0, 0, -live.limits[0][0] / d[0]], [0, 1 / d[1], 0, -live.limits[1][0] / d[1]],
                 [0, 0, 1 / d[2], -live.limits[2][0] / d[2]], [0, 0, 0, 1]];
  const R = aspect.map((a) => a / 2);
  const e = radians(elev), a = radians(azim);
  const ps = [Math.cos(e) * Math.cos(a), Math.cos(e) * Math.sin(a), Math.sin(e)];
  const eye = R.map((r, i) => r + dist * ps[i]);
  const V = [0, 0, Math.abs(radians(normAngle(elev))) > Math.PI / 2 ? -1 : 1];
  const w = unit(eye.map((c, i) => c - R[i]));
  let u = unit(cross(V, w)), v = cross(w, u);
  const r = radians(normAngle(roll));
  if (r !== 0) {                     // proj3d._rotation_about_vector(w, -roll)
    const s = Math.sin(-r), c = Math.cos(-r), t = 2 * Math.sin(-r / 2) ** 2, [x, y, z] = w;
    const M = [[t * x * x + c, t * x * y - z * s, t * x * z + y * s],
               [t * y * x + z * s, t * y * y + c, t * y * z - x * s],
               [t * z * x - y * s, t * z * y + x * s, t * z * z + c]];
    const apply = (p) => M.map((row) => dot(row, p));
    u = apply(u); v = apply(v);
  }
  let view, proj;
  const viewOf = (E) => matmul([[...u, 0], [...v, 0], [...w, 0], [0, 0, 0, 1]],
                               [[1, 0, 0, -E[0]], [0, 1, 0, -E[1]], [0, 0, 1, -E[2]], [0, 0, 0, 1]]);
  const [front, back] = [-dist, dist];
  if (focal === null) {                                   // proj3d._ortho_transformation
    view = viewOf(eye);
    proj = [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, -2, 0], [0, 0, -(front + back), -(front - back)]];
  } else {                                                // proj3d._persp_transformation
    view = viewOf(R.map((c, i) => c + dist * ps[i] * focal));
    proj = [[focal, 0, 0, 0], [0, focal, 0, 0],
            [0, 0, (front + back) / (front - back), -2 * front * back / (front - back)], [0, 0, -1, 0]];
  }
  const M = matmul(proj, matmul(view, world));
  const [box, [vx, vy]] = [live.scene.box, live.scene.view_limits];
  return ([px, py, pz]) => {
    const h = M.map((row) => row[0] * px + row[1] * py + row[2] * pz + row[3]);
    const tx = h[0] / h[3], ty = h[1] / h[3];
    return [box[0] + (tx - vx[0]) / (vx[1] - vx[0]) * box[2],
            box[1] + (1 - (ty - vy[0]) / (vy[1] - vy[0])) * box[3], h[2] / h[3]];
  };
}

// Panes, grid, axis lines, ticks and their labels, placed as axis3d.Axis places them for the
// view, in canvas pixels: {panes, grid, lines, ticks, texts}.
function boxLayout(live, project) {
  const { scene } = live;
  const mins = live.limits.map(([lo]) => lo), maxs = live.limits.map(([, hi]) => hi);
  const corner = (c) => c.map((bit, i) => (bit ? maxs[i] : mins[i]));
  const cube = CORNERS.map((c) => project(corner(c)));
  const meanDepth = (plane) => plane.reduce((s, k) => s + cube[k][2], 0) / 4;
  const highs = [0, 1, 2].map((i) => meanDepth(PLANES[2 * i]) < meanDepth(PLANES[2 * i + 1]));
  const minmax = highs.map((h, i) => (h ? maxs[i] : mins[i]));   // the corner away from the eye
  const maxmin = highs.map((h, i) => (h ? mins[i] : maxs[i]));
  const centers = mins.map((m, i) => (m + maxs[i]) / 2);
  const deltas = mins.map((m, i) => (maxs[i] - m) * 0.08);
  const deltasPerPoint = 48 / ((scene.box[2] + scene.box[3]) * scene.points_per_pixel);
  const away = (p, by, skip) => p.map((c, k) => (k === skip ? c : c + (c - centers[k] < 0 ? -1 : 1) * by[k]));
  const layout = { panes: [], grid: [], lines: [], ticks: [], texts: [] };
  scene.axes.forEach((axis, i) => {
    layout.panes.push({ axis, at: PLANES[highs[i] ? 2 * i + 1 : 2 * i].map((k) => cube[k]) });
    const a = (i + 1) % 3, b = (i + 2) % 3;                        // index - 2 and index - 1
    const j = JUGGLED[i];
    const edge0 = [...minmax]; edge0[j[0]] = maxmin[j[0]];
    const edge1 = [...edge0]; edge1[j[1]] = maxmin[j[1]];
    layout.lines.push({ axis, at: [edge0, edge1].map(project) });
    const dir = TICKDIR[i];
    const delta = highs[dir] ? deltas[dir] : -deltas[dir];
    const [inward, outward] = axis.tick_factors;
    const tickBy = deltas.map((d) => (axis.pad + 8) * deltasPerPoint * d);
    axis.ticks.forEach((t, k) => {
      if (t < mins[i] || t > maxs[i]) return;
      if (scene.grid_on) {
        const at = [...minmax]; at[i] = t;
        const p1 = [...at]; p1[a] = maxmin[a];
        const p2 = [...at]; p2[b] = maxmin[b];
        layout.grid.push({ axis, at: [p1, at, p2].map(project) });
      }
      const at = [...edge0]; at[i] = t;
      const out = [...at]; out[dir] = edge0[dir] + outward * delta;
      const inn = [...at]; inn[dir] = edge0[dir] - inward * delta;
      layout.ticks.push({ axis, at: [out, inn].map(project) });
      layout.texts.push({ text: axis.labels[k], at: project(away(at, tickBy, i)), size: axis.tick_size,
                          ha: axis.tick_ha, va: axis.tick_va, color: [0, 0, 0, 1] });
    });
    if (axis.label) {
      const by = deltas.map((d) => (axis.labelpad + 21) * deltasPerPoint * d);
      const middle = edge0.map((c, k) => (c + edge1[k]) / 2);
      layout.texts.push({ text: axis.label, at: project(away(middle, by, i)), size: axis.label_size,
                          ha: "center", va: "center", color: [0, 0, 0, 1] });
    }
  });
  return layout;
}

// The artists as shapes to paint, far to near: a line or a polygon is one shape, each marker
// of a scatter or of a line's markers another. {item, at (canvas pixels), depth, k}
function itemShapes(live, project) {
  const shapes = [];
  for (const item of live.scene.items) {
    const at = item.points.map(project);
    if (item.kind === "points") {
      at.forEach((p, k) => { if (isFinite(p[0]) && isFinite(p[1])) shapes.push({ item, at: [p], depth: p[2], k }); });
      continue;
    }
    const seen = at.filter(([x, y]) => isFinite(x) && isFinite(y));
    if (seen.length) shapes.push({ item, at: seen, depth: seen.reduce((s, p) => s + p[2], 0) / seen.length });
  }
  return shapes.sort((a, b) => b.depth - a.depth);
}

function write(ctx, { text, at: [x, y], size, ha, va, color }) {
  ctx.font = `${size}px "DejaVu Sans", "Bitstream Vera Sans", sans-serif`;
  ctx.textAlign = ALIGN[ha] || "left"; ctx.textBaseline = BASELINE[va] || "alphabetic";
  ctx.fillStyle = rgba(color); ctx.fillText(text, x, y);
}

function trace(ctx, at, closed = false) {
  ctx.beginPath();
  at.forEach(([x, y], n) => (n ? ctx.lineTo(x, y) : ctx.moveTo(x, y)));
  if (closed) ctx.closePath();
}

function drawAxes(ctx, live) {
  const project = projection(live);
  ctx.setLineDash([]); ctx.lineCap = "butt"; ctx.lineJoin = "round";
  if (live.scene.axis_on) {
    const layout = boxLayout(live, project);
    for (const { axis, at } of layout.panes) {
      trace(ctx, at, true);
      ctx.fillStyle = rgba(axis.pane); ctx.fill();
      ctx.lineWidth = 1 / live.scene.points_per_pixel; ctx.strokeStyle = rgba(axis.pane_edge); ctx.stroke();
    }
    for (const { axis, at } of layout.grid) {
      ctx.lineWidth = axis.grid_width; ctx.strokeStyle = rgba(axis.grid); trace(ctx, at); ctx.stroke();
    }
    for (const { axis, at } of layout.lines) {
      ctx.lineWidth = axis.line_width; ctx.strokeStyle = rgba(axis.line); trace(ctx, at); ctx.stroke();
    }
    for (const { axis, at } of layout.ticks) {
      ctx.lineWidth = axis.tick_width; ctx.strokeStyle = rgba(axis.line); trace(ctx, at); ctx.stroke();
    }
    for (const text of layout.texts) write(ctx, text);
  }
  for (const { item, at, k } of itemShapes(live, project)) {
    if (item.kind === "line") {
      ctx.lineWidth = item.width; ctx.strokeStyle = rgba(item.color);
      ctx.setLineDash(item.dash || []); trace(ctx, at); ctx.stroke(); ctx.setLineDash([]);
    } else if (item.kind === "points") {
      const [x, y] = at[0], size = item.sizes[k];
      ctx.fillStyle = rgba(item.colors[k]);
      if (item.marker) trace(ctx, item.marker.map(([mx, my]) => [x + mx * size, y - my * size]), true);
      else { ctx.beginPath(); ctx.arc(x, y, size / 2, 0, 2 * Math.PI); }
      ctx.fill();
    } else if (item.kind === "polygon") {
      trace(ctx, at, true); ctx.fillStyle = rgba(item.color); ctx.fill();
      if (item.edge[3] > 0 && item.width > 0) { ctx.lineWidth = item.width; ctx.strokeStyle = rgba(item.edge); ctx.stroke(); }
    } else if (item.kind === "text") {
      write(ctx, { ...item, at: at[0] });
    }
  }
}

function render({ model, el }) {
  const stack = document.createElement("div");
  stack.style.position = "relative";
  const canvas = document.createElement("canvas");       // the kernel's picture
  canvas.className = "qc-figure-picture";
  const context = canvas.getContext("2d");
  const overlay = document.createElement("canvas");      // the axes drawn here
  overlay.className = "qc-figure-live";
  const drawn = overlay.getContext("2d");
  overlay.style.position = "absolute"; overlay.style.left = "0"; overlay.style.top = "0";
  overlay.style.touchAction = "none";                     // a drag turns the figure, not the page
  overlay.style.cursor = "grab";
  canvas.style.display = "block";
  stack.append(canvas, overlay);
  const reset = document.createElement("button");
  reset.textContent = "reset view";
  reset.title = "put every 3-D axes back as the notebook drew it";
  el.classList.add("quatcourse-figure");
  el.append(stack, reset);

  function resize([width, height]) {
    for (const c of [canvas, overlay]) {
      c.width = width; c.height = height;
      c.style.width = `${width}px`; c.style.height = `${height}px`;
    }
    queueDraw();
  }

  const lives = [];
  function setScenes() {
    lives.length = 0;
    for (const scene of JSON.parse(model.get("scenes"))) {
      if (scene) lives.push({ scene, view: [...scene.view], limits: scene.limits.map((l) => [...l]) });
    }
    queueDraw();
  }
  let frames = 0, queued = false;
  function draw() {
    queued = false;
    drawn.clearRect(0, 0, overlay.width, overlay.height);
    for (const live of lives) drawAxes(drawn, live);
    frames += 1;
    el.dataset.frames = String(frames);
  }
  function queueDraw() {
    if (!queued) { queued = true; requestAnimationFrame(draw); }
  }

  let painted = Promise.resolve(), pictures = 0, received = 0;
  function picture(x, y, buffer) {
    received += 1;
    el.dataset.received = String(received);
    const decoded = createImageBitmap(new Blob([buffer], { type: "image/png" }));
    painted = painted.then(() => decoded).then((bitmap) => {
      context.clearRect(x, y, bitmap.width, bitmap.height);
      context.drawImage(bitmap, x, y);
      bitmap.close();
      pictures += 1;
      el.dataset.pictures = String(pictures);
      if (pictures === 1) model.send({ type: "drawn" });
    }, (error) => console.error("quatcourse figure: a picture from the kernel did not decode", error));
  }

  function where(e) {
    const box = overlay.getBoundingClientRect();
    return [(e.clientX - box.left) * overlay.width / box.width, (e.clientY - box.top) * overlay.height / box.height];
  }
  let turning = null;                                     // {live, x, y, button}, drawn here
  let dragging = false, inFlight = 0, waiting = null, moves = 0;
  function mouse(type, e) {
    const [x, y] = where(e);
    return { type, x, y, button: e.button, buttons: e.buttons, modifiers: modifiers(e), guiEvent: {} };
  }
  function move(message) {
    inFlight += 1; moves += 1;
    el.dataset.moves = String(moves);
    model.send(message);
  }
  overlay.addEventListener("pointerdown", (e) => {
    try { overlay.setPointerCapture(e.pointerId); } catch { /* not an active pointer: no capture */ }
    overlay.style.cursor = "grabbing";
    e.preventDefault();
    const [x, y] = where(e);
    const live = lives.find(({ scene: { box: [bx, by, bw, bh] } }) => x >= bx && x <= bx + bw && y >= by && y <= by + bh);
    if (live) { turning = { live, x, y, button: e.button }; return; }
    dragging = true;
    model.send(mouse("button_press", e));
  });
  overlay.addEventListener("pointermove", (e) => {
    if (turning) {
      const [x, y] = where(e), { live } = turning;
      const [, , w, h] = live.scene.box, dx = x - turning.x, dy = y - turning.y;
      turning.x = x; turning.y = y;
      if (turning.button === 2) {                         // zoom about the middle of the box
        const scale = Math.exp(dy / h);
        live.limits = live.limits.map(([lo, hi]) => {
          const mid = (lo + hi) / 2, half = (hi - lo) / 2 * scale;
          return [mid - half, mid + half];
        });
      } else {                                            // matplotlib's "azel" rotation
        const roll = radians(live.view[2]);
        live.view[0] += (dy / h) * 180 * Math.cos(roll) + (dx / w) * 180 * Math.sin(roll);
        live.view[1] += (dy / h) * 180 * Math.sin(roll) - (dx / w) * 180 * Math.cos(roll);
      }
      queueDraw();
      return;
    }
    if (!dragging) return;
    const message = mouse("motion_notify", e);
    if (inFlight < MOVES_IN_FLIGHT) move(message); else waiting = message;
  });
  function release(e) {
    overlay.style.cursor = "grab";
    if (turning) { turning = null; return; }
    if (!dragging) return;
    dragging = false;
    if (waiting) { move(waiting); waiting = null; }
    model.send(mouse("button_release", e));
  }
  overlay.addEventListener("pointerup", release);
  overlay.addEventListener("pointercancel", release);
  overlay.addEventListener("contextmenu", (e) => e.preventDefault());   // the right button zooms
  reset.addEventListener("click", () => { setScenes(); model.send({ type: "reset" }); });

  function fromKernel(message, buffers) {
    switch (message.type) {
      case "picture": picture(message.x, message.y, buffers[0]); break;
      case "draw": model.send({ type: "draw" }); break;   // WebAgg's draw_idle: draw now
      case "moved":
        inFlight = Math.max(0, inFlight - 1);
        if (waiting && inFlight < MOVES_IN_FLIGHT) { move(waiting); waiting = null; }
        break;
      default: break;   // figure_label, message, capture_scroll, ...: nothing to show for them
    }
  }
  const resized = () => resize(model.get("size"));
  model.on("msg:custom", fromKernel);
  model.on("change:size", resized);
  model.on("change:scenes", setScenes);
  resize(model.get("size"));
  setScenes();
  // Asked for a picture of the whole figure, and again every few seconds until one comes: a
  // view drawn while its kernel is still busy (Run All) must not stay blank for want of one
  // message. el.dataset.refreshes counts the asks, el.dataset.received the pictures that came.
  let refreshes = 0;
  const refresh = () => {
    if (received) return;
    refreshes += 1;
    el.dataset.refreshes = String(refreshes);
    model.send({ type: "refresh" });
    asking = setTimeout(refresh, 5000);
  };
  let asking = null;
  refresh();
  return () => {
    clearTimeout(asking);
    model.off("msg:custom", fromKernel); model.off("change:size", resized); model.off("change:scenes", setScenes);
  };
}

export { projection, boxLayout, itemShapes };   // for tests/test_figure_js.py
export default { render };
