// The rotation explorer's view (quatcourse.explorer.RotationExplorer). THREE is three.js, and
// toThree, drawer and viewRenderer come from view.js: the module prelude
// quatcourse.explorer.esm writes before this file.
//
// The browser only draws and reports the drag: the arcball turns the aeroplane at once (so the
// drag feels physical) and sends the new quaternion [w, x, y, z] to Python, 20 times a second
// at most; every number in the panel is the `readout` Python computes from it.

const CSS = `
.qc-explorer { display: flex; gap: 12px; font: 12px/1.35 var(--jp-code-font-family, monospace);
  color: var(--jp-content-font-color1, #222); }
.qc-explorer canvas.qc-view { border: 1px solid #ccc; cursor: grab; touch-action: none; }
.qc-explorer .qc-panel { min-width: 300px; }
.qc-explorer .qc-panel table { border-collapse: collapse; }
.qc-explorer .qc-panel td { padding: 0 6px; text-align: right; }
.qc-explorer input { width: 200px; font: inherit; }
.qc-explorer .qc-error { color: #c00; min-height: 1.3em; }
.qc-explorer .qc-q { color: #7b3fa0; } .qc-explorer .qc-mq { color: #d9731a; }
`;

function fmt(x, digits = 4) {
  return (x + 0 === 0 ? 0 : x).toFixed(digits);
}

function fromThree(t) {
  return [t.w, t.x, t.y, t.z];
}

// A point of the canvas on the arcball: the unit ball in front of the camera, or, outside its
// rim, the rim itself (Shoemake's arcball), in the camera's axes.
function onBall(event, canvas) {
  const r = canvas.getBoundingClientRect();
  const s = Math.min(r.width, r.height) / 2;
  const x = (event.clientX - r.left - r.width / 2) / s;
  const y = -(event.clientY - r.top - r.height / 2) / s;
  const d2 = x * x + y * y;
  return d2 < 1 ? new THREE.Vector3(x, y, Math.sqrt(1 - d2)) : new THREE.Vector3(x, y, 0).normalize();
}

function arrow(colour, length) {
  const a = new THREE.ArrowHelper(new THREE.Vector3(1, 0, 0), new THREE.Vector3(), length,
                                  colour, 0.12 * length, 0.06 * length);
  return a;
}

function frameOf(length, opacity) {
  const g = new THREE.Group();
  const dirs = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  const colours = [0xd62728, 0x2ca02c, 0x1f77b4];
  dirs.forEach((d, i) => {
    const a = arrow(colours[i], length);
    a.setDirection(new THREE.Vector3(...d));
    a.traverse((o) => { if (o.material) { o.material.transparent = opacity < 1; o.material.opacity = opacity; } });
    g.add(a);
  });
  return g;
}

function aeroplane(mesh, colour, opacity) {
  const geometry = new THREE.BufferGeometry();
  const positions = [];
  for (const face of mesh.faces) for (const i of face) positions.push(...mesh.vertices[i]);
  geometry.setAttribute("position", new THREE.Float32BufferAttribute(positions, 3));
  geometry.computeVertexNormals();
  const material = new THREE.MeshLambertMaterial({ color: colour, side: THREE.DoubleSide,
                                                   transparent: opacity < 1, opacity });
  const body = new THREE.Mesh(geometry, material);
  body.add(new THREE.LineSegments(new THREE.EdgesGeometry(geometry),
                                  new THREE.LineBasicMaterial({ color: 0x333333 })));
  return body;
}

// The great circle through 1 and the axis: w across, |(x, y, z)| up; q and -q opposite.
function drawCircle(ctx, size, circle) {
  const c = size / 2, r = size * 0.36;
  ctx.clearRect(0, 0, size, size);
  ctx.strokeStyle = "#888"; ctx.lineWidth = 1;
  ctx.beginPath(); ctx.arc(c, c, r, 0, 2 * Math.PI); ctx.stroke();
  ctx.beginPath(); ctx.moveTo(c - r - 8, c); ctx.lineTo(c + r + 8, c);
  ctx.moveTo(c, c - r - 8); ctx.lineTo(c, c + r + 8); ctx.stroke();
  ctx.fillStyle = "#555"; ctx.font = "11px sans-serif";
  ctx.fillText("w", c + r + 10, c + 4); ctx.fillText("|x, y, z|", c + 4, c - r - 10);
  if (!circle) return;
  const [w, s] = circle;
  const px = (a) => c + r * a, py = (b) => c - r * b;
  ctx.setLineDash([4, 3]); ctx.strokeStyle = "#7b3fa0";
  ctx.beginPath(); ctx.moveTo(px(w), py(s)); ctx.lineTo(px(-w), py(-s)); ctx.stroke();
  ctx.setLineDash([]);
  ctx.fillStyle = "#7b3fa0"; ctx.beginPath(); ctx.arc(px(w), py(s), 6, 0, 2 * Math.PI); ctx.fill();
  ctx.fillText("q", px(w) + 8, py(s) - 6);
  ctx.fillStyle = "#d9731a"; ctx.fillRect(px(-w) - 5, py(-s) - 5, 10, 10);
  ctx.fillText("−q", px(-w) + 8, py(-s) - 6);
}

async function render({ model, el }) {
  await loadThree();
  el.classList.add("qc-explorer-view");   // for tools/browser_check.py
  const style = document.createElement("style");
  style.textContent = CSS;
  el.appendChild(style);
  const root = document.createElement("div");
  root.className = "qc-explorer";
  el.appendChild(root);

  const size = 340;
  const renderer = viewRenderer(size);
  const canvas = renderer.domElement;
  canvas.className = "qc-view";
  root.appendChild(canvas);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 50);
  camera.up.set(0, 0, 1);                            // z up, as in the course's figures
  camera.position.set(3.2, 2.2, 1.9);
  camera.lookAt(0, 0, 0);
  scene.add(new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, 1, 4);
  scene.add(sun);
  scene.add(frameOf(1.2, 0.3));                      // the world's axes, faint

  const body = new THREE.Group();
  const mesh = model.get("mesh");
  body.add(aeroplane(mesh, 0x9ecae1, 1));
  body.add(frameOf(1.0, 1));
  scene.add(body);
  const ghost = aeroplane(mesh, 0xbbbbbb, 0.45);
  scene.add(ghost);
  const pathGeometry = new THREE.BufferGeometry();
  const path = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: 0x7b3fa0 }));
  scene.add(path);

  const panel = document.createElement("div");
  panel.className = "qc-panel";
  root.appendChild(panel);
  const numbers = document.createElement("div");
  numbers.className = "qc-numbers";
  panel.appendChild(numbers);
  const sphere = document.createElement("canvas");
  sphere.width = sphere.height = 150;
  sphere.className = "qc-circle";
  panel.appendChild(sphere);
  const inputs = {};
  for (const [kind, label, hint] of [["quaternion", "q =", "w, x, y, z"],
                                     ["axis_angle", "axis, angle =", "x, y, z, degrees"]]) {
    const row = document.createElement("div");
    row.innerHTML = `<label>${label} <input class="qc-type-${kind}" placeholder="${hint}"></label>`;
    const input = row.querySelector("input");
    input.addEventListener("keydown", (e) => {
      if (e.key === "Enter") {
        model.set("typed", { kind, text: input.value, at: Date.now() });
        model.save_changes();
      }
      e.stopPropagation();                           // keep JupyterLab's shortcuts out of the box
    });
    inputs[kind] = input;
    panel.appendChild(row);
  }
  const error = document.createElement("div");
  error.className = "qc-error";
  panel.appendChild(error);

  // Drawing: at most once per animation frame, and only when something changed.
  const redraw = drawer(renderer, scene, camera, el, model);

  function showState() {
    body.quaternion.copy(toThree(model.get("quaternion")));
    const other = model.get("other");
    ghost.visible = !!other;
    if (other) ghost.quaternion.copy(toThree(other));
    redraw();
  }

  function showReadout() {
    const r = model.get("readout");
    if (!r || !r.q) return;
    const row = (v) => v.map((x) => `<td>${fmt(x)}</td>`).join("");
    const axis = r.axis ? `[${r.axis.map((x) => fmt(x)).join(", ")}]` : "undefined (no turn)";
    numbers.innerHTML = `
      <div class="qc-q">q = [<span class="qc-quaternion">${r.q.map((x) => fmt(x)).join(", ")}</span>]</div>
      <div class="qc-mq">−q = [${r.minus_q.map((x) => fmt(x)).join(", ")}] (the same rotation)</div>
      <div>axis ${axis}, angle ${fmt(r.angle_deg, 2)}°</div>
      <div>R(q) =</div><table>${r.matrix.map((m) => `<tr>${row(m)}</tr>`).join("")}</table>
      <div>Euler ZYX: yaw ${fmt(r.euler_deg[0], 2)}°, pitch ${fmt(r.euler_deg[1], 2)}°,
        roll ${fmt(r.euler_deg[2], 2)}°${r.gimbal_lock ? " (gimbal lock: roll set to 0)" : ""}</div>`;
    drawCircle(sphere.getContext("2d"), sphere.width, r.circle);
    pathGeometry.setAttribute("position", new THREE.Float32BufferAttribute(r.path.flat(), 3));
    path.visible = r.path.length > 0;
    el.dataset.pathPoints = String(r.path.length);   // for tools/browser_check.py
    redraw();
  }

  // The arcball: the drag from a to b turns the aeroplane by the rotation taking a to b (in the
  // camera's axes, turned into the world's), composed before the orientation at the press.
  // The drag is sent to Python at most every SEND_MS (each send brings back a readout to lay
  // out), and once more at the release, so the panel lags the picture by at most that.
  const SEND_MS = 50;
  let dragging = null, sendTimer = null;
  function send() {
    sendTimer = null;
    model.set("quaternion", fromThree(body.quaternion));
    model.save_changes();
  }
  canvas.addEventListener("pointerdown", (e) => {
    try {
      canvas.setPointerCapture(e.pointerId);         // keep the drag when the pointer leaves
    } catch {}                                       // (a scripted pointer cannot be captured)
    dragging = { from: onBall(e, canvas), start: body.quaternion.clone() };
    canvas.style.cursor = "grabbing";
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!dragging) return;
    const turn = new THREE.Quaternion().setFromUnitVectors(dragging.from, onBall(e, canvas));
    const view = camera.quaternion;                  // camera axes -> world axes
    turn.premultiply(view).multiply(view.clone().invert());
    body.quaternion.copy(turn.multiply(dragging.start).normalize());
    redraw();
    if (sendTimer === null) sendTimer = setTimeout(send, SEND_MS);
  });
  const release = () => {
    if (!dragging) return;
    dragging = null;
    canvas.style.cursor = "grab";
    clearTimeout(sendTimer);
    send();
  };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);

  model.on("change:quaternion", () => { if (!dragging) showState(); });
  model.on("change:other", showState);
  model.on("change:readout", showReadout);
  model.on("change:error", () => { error.textContent = model.get("error"); });
  showState();
  showReadout();
  error.textContent = model.get("error");
  return () => renderer.dispose();
}

export default { render };
