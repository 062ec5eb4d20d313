// What every three.js view of the course shares; quatcourse.explorer.esm puts it between
// three.js (as THREE) and the widget's own script.

// three.js keeps quaternions as (x, y, z, w); the course writes [w, x, y, z].
function toThree(q) {
  return new THREE.Quaternion(q[1], q[2], q[3], q[0]);
}

// A redraw() that renders at most once per animation frame, however often it is called. The
// frames drawn are counted in el.dataset.frames and the camera they were drawn from is in
// el.dataset.camera (tools/browser_check.py reads both), and the first one tells Python the
// view is drawn, so it empties the PNG that stood in for it.
function drawer(renderer, scene, camera, el, model) {
  let frames = 0, queued = false;
  function draw() {
    queued = false;
    renderer.render(scene, camera);
    frames += 1;
    el.dataset.frames = String(frames);
    el.dataset.camera = [...camera.position.toArray(), ...camera.quaternion.toArray()]
      .map((c) => c.toFixed(4)).join(",");
    if (frames === 1) model.send({ type: "drawn" });
  }
  return function redraw() {
    if (!queued) { queued = true; requestAnimationFrame(draw); }
  };
}

// A square WebGL view of `size` pixels on white, one canvas pixel per CSS pixel.
function viewRenderer(size) {
  const renderer = new THREE.WebGLRenderer({ antialias: true });
  renderer.setPixelRatio(1);
  renderer.setSize(size, size);
  renderer.setClearColor(0xffffff);
  return renderer;
}
