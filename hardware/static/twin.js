// The rig's live twin (hardware.twin.RigTwin). THREE is three.js, and toThree, drawer and
// viewRenderer come from view.js: the module prelude quatcourse.explorer.esm writes before
// this file. Python computes the pose (yoke and head quaternions [w, x, y, z], line of sight);
// this only draws it, once per animation frame at most, and orbits the camera when dragged.

function box(w, d, h, colour) {
  return new THREE.Mesh(new THREE.BoxGeometry(w, d, h), new THREE.MeshLambertMaterial({ color: colour }));
}

async function render({ model, el }) {
  await loadThree();
  el.classList.add("qc-twin-view");   // for tools/browser_check.py
  const size = 360;
  const renderer = viewRenderer(size);
  const canvas = renderer.domElement;
  canvas.style.cssText = "border: 1px solid #ccc; cursor: grab; touch-action: none;";
  el.appendChild(canvas);
  const label = document.createElement("div");
  label.style.cssText = "font: 12px var(--jp-code-font-family, monospace);";
  el.appendChild(label);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(35, 1, 0.1, 50);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.AmbientLight(0xffffff, 1.6));
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(2, 1, 4);
  scene.add(sun);

  // The base under the pan axis; the yoke turns about z; the head at the tilt axis (origin).
  const base = new THREE.Mesh(new THREE.CylinderGeometry(0.45, 0.5, 0.15, 32),
                              new THREE.MeshLambertMaterial({ color: 0x555555 }));
  base.rotation.x = Math.PI / 2;
  base.position.z = -0.62;
  scene.add(base);
  const yoke = new THREE.Group();
  const floor = box(0.5, 0.62, 0.06, 0x888888); floor.position.z = -0.5; yoke.add(floor);
  for (const side of [-1, 1]) {
    const arm = box(0.12, 0.06, 0.56, 0x888888);
    arm.position.set(0, side * 0.28, -0.25);
    yoke.add(arm);
  }
  scene.add(yoke);
  const head = new THREE.Group();
  head.add(box(0.5, 0.3, 0.26, 0x9ecae1));
  const lens = new THREE.Mesh(new THREE.CylinderGeometry(0.09, 0.09, 0.14, 24),
                              new THREE.MeshLambertMaterial({ color: 0x222222 }));
  lens.rotation.z = -Math.PI / 2;
  lens.position.x = 0.31;
  head.add(lens);
  scene.add(head);
  const sightGeometry = new THREE.BufferGeometry();
  const sight = new THREE.Line(sightGeometry, new THREE.LineBasicMaterial({ color: 0x7b3fa0 }));
  scene.add(sight);
  const target = new THREE.Mesh(new THREE.SphereGeometry(0.08, 16, 12),
                                new THREE.MeshBasicMaterial({ color: 0xd62728 }));
  scene.add(target);

  // The camera orbits the origin: drag across for azimuth, up and down for elevation.
  let azimuth = -1.0, elevation = 0.45;
  const distance = 5.2;
  function placeCamera() {
    camera.position.set(distance * Math.cos(elevation) * Math.cos(azimuth),
                        distance * Math.cos(elevation) * Math.sin(azimuth),
                        distance * Math.sin(elevation));
    camera.lookAt(0, 0, -0.15);
  }

  let updates = 0;
  const redraw = drawer(renderer, scene, camera, el, model);

  function showPose() {
    const pose = model.get("pose");
    if (!pose || !pose.head) return;
    updates += 1;
    el.dataset.updates = String(updates);
    yoke.quaternion.copy(toThree(pose.yoke));
    head.quaternion.copy(toThree(pose.head));
    sightGeometry.setAttribute("position", new THREE.Float32BufferAttribute(
      [0, 0, 0, ...pose.sight.map((c) => 1.5 * c)], 3));
    target.visible = !!pose.target;
    if (pose.target) target.position.set(...pose.target.map((c) => 1.25 * c));
    label.textContent = `pose ${pose.update}`;
    redraw();
  }

  let drag = null;
  canvas.addEventListener("pointerdown", (e) => {
    canvas.setPointerCapture(e.pointerId);
    drag = { x: e.clientX, y: e.clientY, azimuth, elevation };
  });
  canvas.addEventListener("pointermove", (e) => {
    if (!drag) return;
    azimuth = drag.azimuth - (e.clientX - drag.x) * 0.01;
    elevation = Math.max(-1.5, Math.min(1.5, drag.elevation + (e.clientY - drag.y) * 0.01));
    placeCamera();
    redraw();
  });
  const release = () => { drag = null; };
  canvas.addEventListener("pointerup", release);
  canvas.addEventListener("pointercancel", release);

  model.on("change:pose", showPose);
  placeCamera();
  showPose();
  redraw();
  return () => renderer.dispose();
}

export default { render };
