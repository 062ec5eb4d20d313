"""Run the course's live 3-D views in a real browser: JupyterLab driven by headless Chromium.

    python tools/browser_check.py            # make browser: installs what it needs, then this

It copies the notebooks to a temporary folder (so nothing JupyterLab does can touch the
committed ones), starts JupyterLab there on 127.0.0.1 with a token and a free port, and opens
them in the system's Chromium (/usr/bin/chromium, driven by playwright; playwright's own browser
download is never used). Then:

Each notebook is opened alone, in a workspace of its own, after the previous one's kernel is
shut down, and run once its kernel is idle. Then:

1. notebook 04: runs every cell; drags the rotation explorer's aeroplane with the mouse and
   checks that the picture changed and that the quaternion the panel shows (computed by the
   kernel) changed; measures the redraw rate during the drag (frames the view drew per second,
   each frame a new orientation); drags a 3-D axes of a turnable matplotlib figure (the double
   cover, which the browser draws itself), checks that its camera turned and measures its
   frames a second likewise; then drags the check's own figure at the end of its copy of the
   notebook (:data:`KERNEL_FIGURE_CELL`), whose 3-D axes the kernel redraws, checks that it
   turned and reports the pictures a second the page painted;
2. notebook 08: runs every cell; drags the explorer that draws the slerp path from a second
   orientation, and checks that it turned, its numbers followed and the path is drawn;
3. notebook 10: runs every cell, then plays the live cell again with the twin's view up:
   while ``Rig.play`` streams the tour in real time, counts the poses the twin receives per
   second; reads from the cell's output the rate the rig achieved, what it said of its timing,
   and the longest time the twin's callback took; if the rate was missed, plays the cell once
   more and reports both; drags the twin and checks that its camera turned;

and fails if a view does not turn, the explorer's or the figure's drag redraws under 30 frames
per second, the twin updates under 20 times a
second, the rig misses its rate, the browser logs an error, or the browser asks any host but
127.0.0.1 for anything (every request is routed through a check that aborts and records it).
Every wait has a timeout; JupyterLab is shut down however the run ends. The browser side runs
at a lower priority than the kernel (:func:`lower_priority`), as a live view should beside a
control loop.
"""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import re
import secrets
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import traceback
import urllib.request
from urllib.parse import urlparse

import nbformat
from playwright.sync_api import TimeoutError as PlaywrightTimeout
from playwright.sync_api import sync_playwright

ROOT = pathlib.Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
MIN_DRAG_FPS = 30.0
MIN_TWIN_HZ = 20.0
#: The rate notebook 10's live cell plays at, and how much of it the rig must achieve.
RIG_RATE_HZ = 50.0
RIG_RATE_KEPT = 0.98
RUN_TIMEOUT_S = 120.0
LIVE_LINE = re.compile(r"(\d+) goals at ([\d.]+) Hz, (\d+) late; the twin showed (\d+) of (\d+) readings"
                       r".*at most ([\d.]+) ms")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def jupyterlab(folder: pathlib.Path):
    """JupyterLab serving ``folder`` on 127.0.0.1; yields its base URL and token."""
    port, token = free_port(), secrets.token_hex(16)
    settings = folder / ".lab-settings"
    # No autosave; every cell in the page (JupyterLab 4 otherwise leaves cells out of view
    # out of the page, so a view further down would never be drawn); the notebook's own
    # kernel started without asking (the dialog otherwise comes when another kernel runs).
    for plugin, values in [("docmanager-extension/plugin", {"autosave": False}),
                           ("notebook-extension/tracker", {"windowingMode": "none"})]:
        path = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values))
    command = [
        str(pathlib.Path(sys.executable).parent / "jupyter"), "lab", "--no-browser",
        "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}", "--ServerApp.port_retries=0",
        f"--IdentityProvider.token={token}", f"--ServerApp.root_dir={folder}",
        f"--LabApp.user_settings_dir={settings}", f"--LabApp.workspaces_dir={folder / '.workspaces'}",
        "--LabApp.news_url=", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
    ]
    if os.geteuid() == 0:
        command.append("--allow-root")
    log = open(folder / "jupyterlab.log", "w")
    server = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60.0
        while True:
            try:
                urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2).read()
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    log_text = (folder / "jupyterlab.log").read_text()
                    raise RuntimeError("JupyterLab did not start:\n" + log_text) from None
                time.sleep(0.3)
        yield base, token
    finally:
        server.terminate()
        try:
            server.wait(15)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait(5)
        log.close()


def sessions(base: str, token: str) -> list[dict]:
    """The server's sessions (notebook path and kernel state each), from its REST API."""
    return json.load(urllib.request.urlopen(f"{base}/api/sessions?token={token}", timeout=10))


def shut_down_kernels(base: str, token: str) -> None:
    """End every session and its kernel (the previous notebook's), through the server's REST API."""
    for session in sessions(base, token):
        request = urllib.request.Request(f"{base}/api/sessions/{session['id']}?token={token}",
                                         method="DELETE")
        urllib.request.urlopen(request, timeout=30).read()


def run_all(page, base: str, token: str, notebook: str) -> None:
    """Open ``notebook`` alone in a fresh workspace and run all its cells (Run > Run All Cells).

    A workspace of its own, so JupyterLab does not reopen the notebook checked before it beside
    this one (Run All would then go to whichever tab was current, and the cells of both would be
    in the page); the run starts once this notebook's kernel is idle, and is checked to have
    started.
    """
    shut_down_kernels(base, token)
    workspace = notebook.split("_")[0]
    page.goto(f"{base}/lab/workspaces/check-{workspace}/tree/{notebook}?token={token}", timeout=60_000)
    panel = page.locator(".jp-NotebookPanel")
    panel.locator(".jp-Cell").first.wait_for(timeout=60_000)
    if panel.count() != 1:
        raise RuntimeError(f"{panel.count()} notebooks are open, expected {notebook} alone")
    kernel_idle(page, base, token, notebook)
    # Run All before the page is connected to the kernel only clears the prompts; so once the
    # server has the kernel idle, run, and run again if no cell was queued ([*]) after a while.
    for _ in range(4):
        page.locator(".lm-MenuBar-item", has_text="Run").first.click()
        page.locator('.lm-Menu-item[data-command="runmenu:run-all"]').click(timeout=10_000)
        with contextlib.suppress(PlaywrightTimeout):
            page.wait_for_function(
                "() => [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')]"
                ".some((p) => p.textContent.includes('*'))", timeout=15_000)
            return
    raise RuntimeError(f"could not start running {notebook}")


def kernel_idle(page, base: str, token: str, notebook: str, timeout_s: float = 60.0) -> None:
    """Wait until the server has ``notebook``'s kernel started and idle.

    It waits in ``page.wait_for_timeout``, never ``time.sleep``: the page's requests pass
    through this process (the route that keeps them on the machine), and playwright serves
    them only while it is called, so a sleep here would hold up the page's own kernel start.
    """
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if any(s["path"].endswith(notebook) and s["kernel"]["execution_state"] == "idle"
               for s in sessions(base, token)):
            return
        page.wait_for_timeout(300)
    raise RuntimeError(f"{notebook}'s kernel did not start in {timeout_s:.0f} s")


def wait_until_done(page, timeout_s: float = RUN_TIMEOUT_S) -> None:
    """Every code cell has run: no ``[*]`` prompt and every prompt numbered."""
    page.wait_for_function(
        """() => {
            const prompts = [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')];
            return prompts.length > 0 && prompts.every((p) => /\\[\\d+\\]/.test(p.textContent));
        }""", timeout=timeout_s * 1000)


def drag(page, box, duration_s: float = 1.5, dx: float = 120.0, dy: float = 50.0,
         at: tuple[float, float] = (0.35, 0.4)) -> float:
    """Drag across ``box`` from ``at`` (fractions of its width and height) by ``dx``, ``dy`` pixels
    for ``duration_s`` with a move every 8 ms; returns the seconds taken."""
    x0, y0 = box["x"] + box["width"] * at[0], box["y"] + box["height"] * at[1]
    page.mouse.move(x0, y0)
    page.mouse.down()
    start = time.perf_counter()
    while (elapsed := time.perf_counter() - start) < duration_s:
        f = elapsed / duration_s
        page.mouse.move(x0 + dx * f, y0 + dy * f)
        page.wait_for_timeout(8)
    page.mouse.up()
    return time.perf_counter() - start


# Whether a view turned is read from the page, not from screenshots: a screenshot needs a new
# frame from Chromium's compositor, and in some runs here (2 of 5 after make test, 1 of 3 on
# its own) a capture never got one and timed out after a minute, with the machine idle.
def drawn_frames(view) -> int:
    """The frames a three.js view has drawn (``static/view.js``'s ``drawer``)."""
    return int(view.get_attribute("data-frames") or 0)


def painted_figure(page, figure):
    """A turnable figure, scrolled into view once the kernel's first picture is painted in it."""
    figure.scroll_into_view_if_needed()
    page.wait_for_function("(div) => Number(div.dataset.pictures || 0) > 0",
                           arg=figure.element_handle(), timeout=30_000)
    return figure


def pixels(canvas) -> str:
    """A 2-D canvas's picture, as the page holds it (a PNG data URL)."""
    return canvas.evaluate("(c) => c.toDataURL()")


def run_to_explorer(page, base: str, token: str, notebook: str):
    """Run ``notebook`` and bring its first explorer into view; returns the view and its ``q``."""
    run_all(page, base, token, notebook)
    view = page.locator(".qc-explorer-view").first
    view.locator("canvas.qc-view").wait_for(timeout=90_000)
    wait_until_done(page)
    view.scroll_into_view_if_needed()
    shown = view.locator(".qc-quaternion")
    shown.wait_for(timeout=30_000)
    return view, shown


def drag_explorer(page, view, before_q: str, duration_s: float = 1.5) -> None:
    """Drag the explorer's aeroplane with the mouse and wait for the panel's ``q`` to change."""
    drag(page, view.locator("canvas.qc-view").bounding_box(), duration_s=duration_s)
    page.wait_for_function("([el, q]) => el.querySelector('.qc-quaternion').textContent !== q",
                           arg=[view.element_handle(), before_q], timeout=10_000)


def check_explorer_and_figure(page, base: str, token: str, results: dict) -> None:
    view, shown = run_to_explorer(page, base, token, "04_quaternions.ipynb")
    before_q = shown.inner_text()
    results["drag_fps"], drawn, offered, seconds = measured_drag(page, view, SCRIPTED_DRAG, results, "drag")
    results["page_fps"] = offered / seconds
    frames = drawn_frames(view)
    drag_explorer(page, view, before_q)                           # and with the mouse itself
    after_q = shown.inner_text()
    results["explorer_view_turned"] = drawn_frames(view) > frames
    results["explorer_quaternion"] = (before_q, after_q)
    print(f"explorer: q [{before_q}] -> [{after_q}]; {drawn} frames in {seconds:.2f} s of drag, "
          f"{results['drag_fps']:.0f} fps (the page offered {results['page_fps']:.0f} frames a second)")

    # The double cover's figure: a circle (2-D) on the left of each row, a 3-D frame on the
    # right, which the browser draws itself; the drag starts inside the top row's 3-D axes.
    figure = painted_figure(page, page.locator(".quatcourse-figure").first)
    live = figure.locator("canvas.qc-figure-live")
    before = pixels(live)
    results["figure_fps"], drawn, _, seconds = measured_drag(
        page, figure, scripted_drag("canvas.qc-figure-live", FIGURE_3D_AXES), results, "figure")
    scripted = pixels(live)
    drag(page, live.bounding_box(), duration_s=1.0, dx=-80.0, dy=-20.0, at=FIGURE_3D_AXES)
    page.wait_for_timeout(300)                       # and with the mouse
    results["figure_view_turned"] = before != scripted != pixels(live)
    print(f"matplotlib figure (drawn in the browser): camera turned {results['figure_view_turned']}; "
          f"{drawn} frames in {seconds:.2f} s of drag, {results['figure_fps']:.0f} fps")

    # The check's own figure at the end of the notebook: mathtext, which the browser does not
    # draw, so the kernel redraws its 3-D axes (DraggedAxesRedraw) and sends pictures.
    figure = painted_figure(page, page.locator(".quatcourse-figure").last)
    picture = figure.locator("canvas.qc-figure-picture")
    before = pixels(picture)
    painted, moves, offered, seconds = page.evaluate(SCRIPTED_FIGURE_DRAG, figure.element_handle())
    page.wait_for_timeout(1000)                      # the release's full redraw
    results["kernel_figure_fps"] = painted / seconds
    results["kernel_figure_turned"] = before != pixels(picture)
    print(f"matplotlib figure (drawn by the kernel): camera turned {results['kernel_figure_turned']}; "
          f"{painted} pictures painted in {seconds:.2f} s of drag, {results['kernel_figure_fps']:.0f} a "
          f"second ({moves} of {offered} pointer moves sent to the kernel)")


#: A cell the check adds to its copy of notebook 04: a figure whose 3-D axes the browser
#: cannot draw itself (a mathtext label), so dragging it exercises the kernel's redraw.
KERNEL_FIGURE_CELL = """\
import matplotlib.pyplot as plt
from quatcourse.explorer import turnable

fig = plt.figure(figsize=(4, 3.5))
ax = fig.add_subplot(projection="3d")
ax.plot([0, 1], [0, 1], [0, 1])
ax.text(0, 0, 1, r"$\\theta$")
turnable(fig)"""


def measured_drag(page, element, script: str, results: dict, name: str) -> tuple[float, int, int, float]:
    """Frames a second drawn during a scripted drag, the best of up to three.

    A drag of 1.5 s measures the view, and also whatever else this two-core machine is doing
    at that moment (in CI it runs right after make test): up to three drags, until one
    reaches the rate; every one is reported (``results[name + "_attempts"]``).
    """
    attempts = []
    for _ in range(3):
        drawn, offered, seconds = page.evaluate(script, element.element_handle())
        attempts.append(drawn / seconds)
        if attempts[-1] >= MIN_DRAG_FPS:
            break
        page.wait_for_timeout(2000)
    if len(attempts) > 1:
        results[f"{name}_attempts"] = [round(a) for a in attempts]
    return attempts[-1], drawn, offered, seconds


def check_slerp_path(page, base: str, token: str, results: dict) -> None:
    """Notebook 08's explorer with a second orientation: the slerp path is drawn and follows a drag."""
    view, shown = run_to_explorer(page, base, token, "08_interpolation.ipynb")
    before_q, frames = shown.inner_text(), drawn_frames(view)
    drag_explorer(page, view, before_q, duration_s=1.0)
    page.wait_for_timeout(300)
    results["path_points"] = int(view.get_attribute("data-path-points") or 0)
    results["path_view_turned"] = drawn_frames(view) > frames
    print(f"slerp path (notebook 08): q [{before_q}] -> [{shown.inner_text()}], the path drawn with "
          f"{results['path_points']} points, picture changed {results['path_view_turned']}")


PROMPTS = ("() => [...document.querySelectorAll('.jp-CodeCell .jp-InputArea-prompt')]"
           ".map((p) => p.textContent).join(' ')")
DIALOGS = "() => [...document.querySelectorAll('.jp-Dialog')].map((d) => d.innerText).join(' | ')"
#: What each turnable figure in the page says of itself: pictures asked for, received, painted.
FIGURES = "() => [...document.querySelectorAll('.quatcourse-figure')].map((f) => JSON.stringify(f.dataset))"


def twin_cell_state(page) -> str:
    """What the twin's cell shows: its prompt, and the kinds of its outputs."""
    return page.evaluate("""() => {
        const cell = [...document.querySelectorAll('.jp-CodeCell')]
            .find((c) => c.innerText.includes('RigTwin(target'));
        if (!cell) return 'no twin cell';
        const outputs = [...cell.querySelectorAll('.jp-OutputArea-output')]
            .map((o) => o.dataset.mimeType || o.firstElementChild?.className || 'empty');
        const prompt = cell.querySelector('.jp-InputArea-prompt').textContent;
        return `prompt ${prompt}, outputs ${outputs.join(', ')}`;
    }""")


def check_twin(page, base: str, token: str, results: dict) -> None:
    run_all(page, base, token, "10_gimbal_rig.ipynb")
    view = page.locator(".qc-twin-view").first
    try:
        view.wait_for(timeout=90_000)
    except PlaywrightTimeout:
        print(f"the twin's view did not appear: {twin_cell_state(page)}", file=sys.stderr)
        raise
    live = page.locator(".jp-CodeCell", has_text="live = rig.play").first
    wait_until_done(page)
    # The live cell is played again, now that the page is idle and the twin's view is up (in
    # Run All the kernel may reach the cell before the browser has drawn the view). This
    # two-core virtual machine stops now and then for about 0.1 s (the rig says so: "this
    # computer stalled"): if the rate is missed, the cell is played once more and both plays
    # are reported. A twin that slowed the loop would miss it on every play.
    for attempt in range(2):
        if attempt:
            results["first_play"] = results["rig_line"]
        live.locator(".jp-InputArea-editor").click()
        page.keyboard.press("Control+Enter")
        measure_live(page, view, live, results)
        if results["rig_hz"] >= RIG_RATE_KEPT * RIG_RATE_HZ:
            break
    view.scroll_into_view_if_needed()
    canvas = view.locator("canvas").first
    before, frames = view.get_attribute("data-camera"), drawn_frames(view)
    drag(page, canvas.bounding_box(), duration_s=0.8)
    page.wait_for_timeout(200)
    results["twin_view_turned"] = view.get_attribute("data-camera") != before and drawn_frames(view) > frames


def measure_live(page, view, live, results: dict) -> None:
    """While notebook 10's live cell plays, count the poses the twin receives a second; read
    the rate the rig achieved, what it said of its timing, and what the twin cost the loop."""
    prompt = live.locator(".jp-InputArea-prompt")
    page.wait_for_function("(p) => p.textContent.includes('*')", arg=prompt.element_handle(),
                           timeout=30_000, polling=20)     # queued or running
    samples = []                                    # (time, poses received) while the rig plays
    deadline = time.monotonic() + RUN_TIMEOUT_S
    while "*" in prompt.inner_text() and time.monotonic() < deadline:
        samples.append((time.monotonic(), int(view.get_attribute("data-updates") or 0)))
        page.wait_for_timeout(50)
    output = live.locator(".jp-OutputArea-output", has_text="the twin showed")
    moving = [(t, n) for (t, n), (_, before) in zip(samples[1:], samples) if n != before]
    if len(moving) < 2:
        raise AssertionError(f"the twin received no stream of poses: {samples[-3:]}")
    (t0, n0), (t1, n1) = moving[0], moving[-1]
    results["twin_hz"] = (n1 - n0) / (t1 - t0)
    results["twin_line"] = f"{n1 - n0} poses in {t1 - t0:.2f} s, {results['twin_hz']:.0f} a second"
    page.wait_for_function("(p) => /\\[\\d+\\]/.test(p.textContent)", arg=prompt.element_handle(),
                           timeout=RUN_TIMEOUT_S * 1000)
    text = output.first.inner_text()                # with what the rig said of its timing
    steps, rate, late, shown, readings, cost_ms = LIVE_LINE.search(text).groups()
    results["rig_hz"], results["rig_late"] = float(rate), int(late)
    said = "".join(f"; {s.strip()}" for s in text.splitlines()[1:] if s.strip())
    results["rig_line"] = f"{steps} goals at {rate} Hz, {late} late{said}"
    results["twin_cost_ms"] = float(cost_ms)
    print(f"twin: {results['twin_line']} in the browser; the rig: {results['rig_line']}; "
          f"the twin showed {shown} of {readings} readings and cost the loop at most {cost_ms} ms a reading")


#: A drag of the explorer's aeroplane scripted in the page: the pointer moves on at every
#: animation frame the page offers for 1.5 s (as a real mouse does, which sends 60 to 1000
#: moves a second), counting the frames the view draws, each a new orientation, and the frames
#: the page offered. Chromium runs without its 60 Hz frame limit (--disable-frame-rate-limit),
#: so this is the rate the view *can* redraw while dragged; on a screen it is capped by the
#: display's refresh, and a loaded machine (other processes on the two cores) lowers it.
#: (playwright's own mouse, which the other drags use, gets only a dozen or so moves a second
#: into headless Chromium on this machine, so it cannot measure this.)
def scripted_drag(canvas: str, at: tuple[float, float] = (0.35, 0.4)) -> str:
    """The page's script for that drag, on the element's ``canvas`` (a CSS selector), from
    ``at`` (fractions of the canvas's width and height)."""
    return """async (el) => {
  const canvas = el.querySelector("CANVAS");
  const r = canvas.getBoundingClientRect();
  const x0 = r.left + AT_X * r.width, y0 = r.top + AT_Y * r.height;
  const send = (type, x, y) => canvas.dispatchEvent(new PointerEvent(type, {
    clientX: x, clientY: y, pointerId: 7, pointerType: "mouse", isPrimary: true, buttons: 1,
    bubbles: true}));
  send("pointerdown", x0, y0);
  const frames = Number(el.dataset.frames), start = performance.now();
  let offered = 0;
  await new Promise((done) => {
    const step = () => {
      const f = (performance.now() - start) / 1500;
      if (f >= 1) return done();
      offered += 1;
      send("pointermove", x0 - 100 * f, y0 + 60 * f);
      requestAnimationFrame(step);
    };
    requestAnimationFrame(step);
  });
  send("pointerup", x0 - 100, y0 + 60);
  return [Number(el.dataset.frames) - frames, offered, (performance.now() - start) / 1000];
}""".replace("CANVAS", canvas).replace("AT_X", str(at[0])).replace("AT_Y", str(at[1]))


SCRIPTED_DRAG = scripted_drag("canvas.qc-view")


#: A drag of a turnable matplotlib figure whose 3-D axes the kernel draws
#: (:class:`quatcourse.explorer.Turnable`), with pointer events every 8 ms for 2 s (not at
#: animation frames: here it is the kernel's pictures that count). The figure sends each move
#: on, with at most two awaiting the kernel's answer; the kernel redraws the dragged 3-D axes
#: alone for each (:class:`quatcourse.explorer.DraggedAxesRedraw`) and sends the changed box as
#: a PNG, which the page decodes and paints: the pictures painted per second
#: (``data-pictures``) are that figure's redraw rate. It starts in the middle of the check's
#: own figure (:data:`KERNEL_FIGURE_CELL`). ``FIGURE_3D_AXES`` (fractions of the canvas's
#: width and height) is inside the top 3-D axes of notebook 04's first turnable figure.
FIGURE_3D_AXES = (0.72, 0.22)
SCRIPTED_FIGURE_DRAG = """async (div) => {
  const canvas = div.querySelector("canvas.qc-figure-live");
  const r = canvas.getBoundingClientRect();
  const x0 = r.left + 0.5 * r.width, y0 = r.top + 0.5 * r.height;
  const send = (type, x, y) => canvas.dispatchEvent(new PointerEvent(type, {
    pointerId: 1, pointerType: "mouse", isPrimary: true, clientX: x, clientY: y, button: 0,
    buttons: type === "pointerup" ? 0 : 1, bubbles: true}));
  const painted = () => Number(div.dataset.pictures || 0);
  const pictures = painted(), sent = Number(div.dataset.moves || 0);
  send("pointerdown", x0, y0);
  const start = performance.now();
  let offered = 0;
  await new Promise((done) => {
    const timer = setInterval(() => {
      const f = (performance.now() - start) / 2000;
      if (f >= 1) { clearInterval(timer); return done(); }
      offered += 1;
      send("pointermove", x0 - 60 * f, y0 + 25 * f);
    }, 8);
  });
  const seconds = (performance.now() - start) / 1000;
  send("pointerup", x0 - 60, y0 + 25);
  return [painted() - pictures, Number(div.dataset.moves) - sent, offered, seconds];
}"""


def machine_state() -> str:
    """What the machine is doing (for a failure's report): load, pressure, the busiest threads."""
    said = [f"load {os.getloadavg()}"]
    for kind in ("cpu", "memory", "io"):
        with contextlib.suppress(OSError):
            pressure = pathlib.Path(f"/proc/pressure/{kind}").read_text()
            said.append(f"{kind} pressure: " + pressure.replace("\n", "; "))
    with contextlib.suppress(OSError, subprocess.SubprocessError):
        threads = subprocess.run(["ps", "-eLo", "pid,tid,ni,stat,pcpu,wchan:20,comm", "--sort=-pcpu"],
                                 capture_output=True, text=True, timeout=10).stdout.splitlines()
        said += threads[:15]
    return "\n".join(said)


def lower_priority(niceness: int = 10) -> None:
    """Run this process, and all it starts from now on, ``niceness`` below the kernel.

    Called once JupyterLab (and so every kernel it starts) runs at the normal priority: the
    browser check, playwright's driver and Chromium with its renderers (which draw WebGL in
    software, SwiftShader) then take what the kernel leaves. On a rig the control loop comes
    first and a live view takes the rest; on this two-core machine the browser side would
    otherwise take the kernel's core now and then for longer than a control period, and the
    rig's rate would measure the test machine, not the twin.
    """
    os.nice(niceness)


def main() -> int:
    if not pathlib.Path(CHROMIUM).exists():
        print(f"{CHROMIUM} is missing: apt-get install chromium (make browser does)", file=sys.stderr)
        return 2
    results: dict = {}
    errors: list[str] = []
    off_machine: list[str] = []
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="quatcourse-browser-") as tmp:
        folder = pathlib.Path(tmp)
        for notebook in ("04_quaternions.ipynb", "08_interpolation.ipynb", "10_gimbal_rig.ipynb"):
            shutil.copy(ROOT / "notebooks" / notebook, folder / notebook)
        copy = nbformat.read(folder / "04_quaternions.ipynb", as_version=4)
        copy.cells.append(nbformat.v4.new_code_cell(KERNEL_FIGURE_CELL))
        nbformat.write(copy, folder / "04_quaternions.ipynb")
        with jupyterlab(folder) as (base, token):
            lower_priority()
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=[
                    "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                    "--ignore-gpu-blocklist", "--disable-background-networking", "--no-first-run",
                    "--disable-gpu-vsync", "--disable-frame-rate-limit"])
                try:
                    context = browser.new_context(viewport={"width": 1400, "height": 1000})

                    def route(r):
                        host = urlparse(r.request.url).hostname
                        if host in ("127.0.0.1", None) or r.request.url.startswith(("data:", "blob:")):
                            r.continue_()
                        else:
                            off_machine.append(r.request.url)
                            r.abort()

                    context.route("**/*", route)
                    page = context.new_page()
                    page.set_default_timeout(60_000)
                    page.on("console", lambda m: errors.append(f"{m.text} {m.location} {m.args}")
                            if m.type == "error" else None)
                    console: list[str] = []                # everything, for a failure's report
                    page.on("console", lambda m: console.append(f"{m.type}: {m.text[:300]}"))
                    page.on("pageerror", lambda e: errors.append(
                        f"{e} (uncaught, in {page.url.rsplit('/', 1)[-1]}, "
                        f"{time.monotonic() - start:.0f} s in)"))
                    try:
                        check_explorer_and_figure(page, base, token, results)
                        check_slerp_path(page, base, token, results)
                        check_twin(page, base, token, results)
                    except Exception:
                        traceback.print_exc()           # first: the page may no longer answer
                        print(f"after {time.monotonic() - start:.0f} s; measured so far: {results}; "
                              f"console errors: {errors}; requests off the machine: {off_machine}",
                              "\nthe page's last console messages:", *console[-20:], sep="\n  ",
                              file=sys.stderr)
                        print("the machine at the failure:", machine_state(), sep="\n", file=sys.stderr)
                        server_log = (folder / "jupyterlab.log").read_text(errors="replace").splitlines()
                        print("JupyterLab's log (kernels' errors land here), its end:", *server_log[-40:],
                              sep="\n  ", file=sys.stderr)
                        shot = pathlib.Path(tempfile.gettempdir()) / "quatcourse-browser-failure.png"
                        with contextlib.suppress(Exception):
                            page.screenshot(path=str(shot), timeout=15_000)
                            print(f"the page at the failure: {shot}", file=sys.stderr)
                            print("prompts:", page.evaluate(PROMPTS), "\ndialogs:", page.evaluate(DIALOGS),
                              "\nfigures:", page.evaluate(FIGURES), file=sys.stderr)
                        raise
                finally:
                    browser.close()
    failures = []
    if not results.get("explorer_view_turned"):
        failures.append("the explorer's picture did not change when dragged")
    q_before, q_after = results.get("explorer_quaternion", ("", ""))
    if q_before == q_after:
        failures.append("the explorer's quaternion did not change when dragged")
    if not results.get("figure_view_turned"):
        failures.append("the matplotlib figure did not turn when dragged")
    if results.get("figure_fps", 0.0) < MIN_DRAG_FPS:
        failures.append(f"the matplotlib figure's drag redrew at {results.get('figure_fps', 0):.0f} fps, "
                        f"under {MIN_DRAG_FPS:.0f}")
    if not results.get("kernel_figure_turned"):
        failures.append("the figure the kernel draws did not turn when dragged")
    if not results.get("path_view_turned"):
        failures.append("notebook 08's explorer did not change when dragged")
    if results.get("path_points", 0) < 2:
        failures.append("notebook 08's explorer drew no slerp path")
    if not results.get("twin_view_turned"):
        failures.append("the twin's camera did not turn when dragged")
    if results.get("drag_fps", 0.0) < MIN_DRAG_FPS:
        failures.append(f"the drag redrew at {results.get('drag_fps', 0):.0f} fps, under {MIN_DRAG_FPS:.0f}")
    if results.get("twin_hz", 0.0) < MIN_TWIN_HZ:
        failures.append(f"the twin updated {results.get('twin_hz', 0):.0f} times a second, "
                        f"under {MIN_TWIN_HZ:.0f}")
    if results.get("rig_hz", 0.0) < RIG_RATE_KEPT * RIG_RATE_HZ:
        failures.append(f"the rig played at {results.get('rig_hz', 0)} Hz with the twin, under "
                        f"{RIG_RATE_KEPT * RIG_RATE_HZ:.0f} Hz")
    failures += [f"browser console error: {e}" for e in errors]
    failures += [f"a request off the machine: {u}" for u in off_machine]
    attempts = "".join(f"; {name} drags {results[name + '_attempts']} fps" for name in ("drag", "figure")
                       if name + "_attempts" in results)
    print(f"explorer drag {results.get('drag_fps', 0):.0f} fps, matplotlib figure drag "
          f"{results.get('figure_fps', 0):.0f} fps{attempts}; a figure the kernel draws "
          f"{results.get('kernel_figure_fps', 0):.0f} pictures/s; twin {results.get('twin_hz', 0):.0f} Hz, "
          f"rig {results.get('rig_hz', 0)} Hz ({results.get('rig_late', '?')} late steps"
          + (f"; played twice, the first: {results['first_play']}" if "first_play" in results else "")
          + f"), the twin's cost to the loop {results.get('twin_cost_ms', '?')} ms a reading; "
          f"{len(errors)} console errors, {len(off_machine)} requests off the machine; "
          f"{time.monotonic() - start:.0f} s")
    for failure in failures:
        print("FAIL:", failure, file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
