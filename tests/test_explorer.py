"""The rotation explorer's Python side: the state it syncs with the browser, without a browser.

The browser only draws and sends the dragged quaternion (``set_state`` is what ipywidgets calls
with a message from it); everything the panel shows is ``readout``, computed here. SciPy is the
independent oracle for the matrix and the Euler angles.
"""

from __future__ import annotations

import base64
import io
import json

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from quatcourse import batch, explorer  # noqa: E402
from quatcourse.explorer import RotationExplorer, turnable  # noqa: E402

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def widget(monkeypatch):
    """An explorer whose messages to the browser are kept in ``widget.sent``."""
    w = RotationExplorer()
    w.sent = []
    monkeypatch.setattr(w.comm, "send", lambda data=None, buffers=None, **_: w.sent.append(data))
    return w


def test_a_drag_from_the_browser_is_normalised_and_sent_back_with_its_readout(widget):
    widget.set_state({"quaternion": [0.0, 0.0, 0.0, 2.0]})      # as a message from the browser
    assert widget.quaternion == [0.0, 0.0, 0.0, 1.0]
    updates = [m["state"] for m in widget.sent if m.get("method") == "update"]
    assert any(s.get("quaternion") == [0.0, 0.0, 0.0, 1.0] for s in updates)
    readouts = [s["readout"] for s in updates if "readout" in s]
    assert readouts and readouts[-1]["q"] == [0.0, 0.0, 0.0, 1.0]
    assert readouts[-1]["angle_deg"] == pytest.approx(180.0)


def test_the_readout_agrees_with_scipy():
    q = batch.normalize([0.3, -0.5, 0.7, 0.4])
    r = RotationExplorer(q).readout
    oracle = Rotation.from_quat(q, scalar_first=True)
    np.testing.assert_allclose(r["matrix"], oracle.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(r["euler_deg"], oracle.as_euler("ZYX", degrees=True), atol=1e-9)
    rotvec = oracle.as_rotvec()
    assert r["angle_deg"] == pytest.approx(np.degrees(np.linalg.norm(rotvec)))
    np.testing.assert_allclose(r["axis"], rotvec / np.linalg.norm(rotvec), atol=1e-12)
    assert not r["gimbal_lock"]


def test_minus_q_sits_opposite_q_and_is_the_same_rotation():
    r = RotationExplorer([0.2, 0.1, -0.9, 0.3]).readout
    np.testing.assert_allclose(r["minus_q"], -np.array(r["q"]))
    np.testing.assert_allclose(batch.to_matrix(r["minus_q"]), r["matrix"], atol=1e-12)
    w, s = r["circle"]
    assert w == pytest.approx(r["q"][0]) and s == pytest.approx(np.linalg.norm(r["q"][1:]))
    assert w**2 + s**2 == pytest.approx(1.0)


def test_the_axis_is_undefined_at_the_identity():
    r = RotationExplorer().readout
    assert r["axis"] is None and r["angle_deg"] == 0.0
    assert r["matrix"] == np.eye(3).tolist()


def test_gimbal_lock_is_reported_not_warned_about():
    w = RotationExplorer(batch.from_euler("ZYX", np.radians([10.0, 90.0, 0.0])))
    assert w.readout["gimbal_lock"]


@pytest.mark.parametrize("bad, error, problem", [
    ([0.0, 0.0, 0.0, 0.0], ValueError, "zero"),
    ([1.0, np.nan, 0.0, 0.0], ValueError, "non-finite"),
    ([1.0, 0.0, 0.0], ValueError, "4 components"),
    ([[1.0, 0.0, 0.0, 0.0]] * 2, ValueError, "one quaternion"),
    ("1, 0, 0, 0", TypeError, "quaternion must be numbers"),
])
def test_a_bad_quaternion_is_refused_naming_the_problem(bad, error, problem):
    w = RotationExplorer([0.0, 1.0, 0.0, 0.0])
    with pytest.raises(error, match=problem):
        w.quaternion = bad
    assert w.quaternion == [0.0, 1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="other"):
        RotationExplorer(other=[0.0, 0.0, 0.0, 0.0])


def test_typing_a_quaternion_or_an_axis_and_angle_moves_the_aeroplane():
    w = RotationExplorer()
    w.type_quaternion("0, 0, 3, 0")
    assert w.quaternion == [0.0, 0.0, 1.0, 0.0] and w.error == ""
    w.type_axis_angle("0 0 2 90°")
    np.testing.assert_allclose(w.quaternion, batch.from_axis_angle([0, 0, 1], np.pi / 2))
    assert w.readout["angle_deg"] == pytest.approx(90.0)


@pytest.mark.parametrize("kind, text, problem", [
    ("quaternion", "1, 2", "type 4 numbers, got 2"),
    ("quaternion", "1, a, 0, 0", "is not 4 numbers"),
    ("quaternion", "0 0 0 0", "zero"),
    ("axis_angle", "0, 0, 0, 30", "axis is zero"),
    ("axis_angle", "1, 0, 0", "type 4 numbers"),
])
def test_typed_text_that_is_not_a_rotation_is_refused_and_the_aeroplane_stays(kind, text, problem):
    w = RotationExplorer([0.0, 1.0, 0.0, 0.0])
    w.set_state({"typed": {"kind": kind, "text": text}})        # as typed in the browser
    assert problem in w.error
    assert w.quaternion == [0.0, 1.0, 0.0, 0.0]
    w.type_quaternion("1, 0, 0, 0")
    assert w.error == ""


def test_the_slerp_path_runs_from_the_other_orientation_to_the_aeroplane():
    a, b = batch.from_axis_angle([0, 0, 1], 0.2), batch.from_axis_angle([0, 1, 0], 1.3)
    w = RotationExplorer(b, other=a)
    path = np.array(w.readout["path"])
    assert path.shape == (explorer.PATH_POINTS, 3)
    np.testing.assert_allclose(path[0], batch.rotate(a, [1, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(path[-1], batch.rotate(b, [1, 0, 0]), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(path, axis=1), 1.0)
    w.other = None
    assert w.readout["path"] == []


def displayed(view, monkeypatch):
    """What displaying ``view`` writes, as [display_id, bundle] lists; updates replace the bundle."""
    outputs = []

    class Handle:
        def __init__(self, index):
            self.index = index

        def update(self, data, raw=False):
            assert raw
            outputs[self.index][1] = data

    def display(data, raw=False, display_id=None):
        assert raw, "the bundles are written as they are"
        outputs.append([display_id, data])
        return Handle(len(outputs) - 1) if display_id else None

    monkeypatch.setattr("IPython.display.display", display)
    view._ipython_display_()
    return outputs


def test_a_png_stands_in_for_the_explorer_until_the_browser_draws_it(monkeypatch):
    w = RotationExplorer([0.0, 0.0, 0.0, 1.0])
    outputs = displayed(w, monkeypatch)
    (stand_in, picture), (_, view) = outputs
    assert stand_in
    assert base64.b64decode(picture["image/png"]).startswith(PNG_MAGIC)
    assert view["application/vnd.jupyter.widget-view+json"]["model_id"] == w.model_id
    assert view["text/plain"] == "RotationExplorer(q = [0.0, 0.0, 0.0, 1.0])"
    assert "image/png" not in view, "nbconvert would pick the widget view and never show the PNG"
    w._handle_custom_msg({"type": "drawn"}, [])            # the browser's first frame
    assert outputs[0][1] == {"text/plain": ""}


def test_the_module_carries_three_js_and_no_network_address():
    source = RotationExplorer._esm.default_value
    assert "export default" in source and "Blob" in source
    assert json.dumps((explorer.STATIC / "three.module.min.js").read_text()) in source
    assert "import(" not in source.replace("import(URL.createObjectURL(", ""), "nothing else is imported"
    assert (explorer.STATIC / "three.LICENSE").read_text().startswith("The MIT License")
    # anywidget gives a widget's module 2 s to load: three.js is compiled in render, not then
    assert not [line for line in source.splitlines() if "await" in line and not line.startswith(" ")]
    assert "async function render({ model, el }) {\n  await loadThree();" in source


def test_a_turnable_figure_is_a_widget_after_one_png(monkeypatch):
    fig = plt.figure(figsize=(3, 3))
    fig.add_subplot(projection="3d")
    shown = turnable(fig)
    assert plt.get_fignums() == [], "pyplot's own backend must not show it a second time"
    assert shown.size == [300, 300]
    (_, picture), (_, view) = displayed(shown, monkeypatch)
    assert view["application/vnd.jupyter.widget-view+json"]["model_id"] == shown.model_id
    assert base64.b64decode(picture["image/png"]).startswith(PNG_MAGIC)
    assert set(view) == {"application/vnd.jupyter.widget-view+json", "text/plain"}
    assert view["text/plain"] == "<figure with 1 axes, 1 to turn with the mouse>"
    outputs = displayed(shown, monkeypatch)
    shown._handle_custom_msg({"type": "drawn"}, [])       # the browser painted its first picture
    assert outputs[0][1] == {"text/plain": ""}
    assert matplotlib.get_backend().lower() == "agg", "pyplot's backend is left as it was"


def test_turnable_takes_only_a_figure():
    with pytest.raises(TypeError, match="matplotlib Figure, got str"):
        turnable("figure")


def test_the_figure_module_loads_nothing_from_the_network():
    source = explorer.Turnable._esm
    assert "export default" in source
    assert "import" not in source and "http" not in source and "fetch(" not in source


def two_row_figure(live: bool = True):
    """Like notebook 04's double cover: a 2-D axes and a 3-D axes on each of two rows.

    ``live=False`` labels each 3-D axes with mathtext, which the browser does not draw, so the
    kernel redraws them (:class:`quatcourse.explorer.DraggedAxesRedraw`).
    """
    fig = plt.figure(figsize=(4, 3.5), dpi=80)
    for row in range(2):
        fig.add_subplot(2, 2, 2 * row + 1).plot([0, 1], [1, 0])
        ax = fig.add_subplot(2, 2, 2 * row + 2, projection="3d")
        ax.plot([0, 1], [0, 1], [0, 1])
        ax.set_title(f"row {row}")
        if not live:
            ax.text(0, 0, 1, r"$\theta$")
    return fig


def test_the_browser_draws_the_3d_axes_it_can_and_the_kernels_picture_leaves_them_out(monkeypatch):
    shown = turnable(two_row_figure())
    assert shown.live == [shown.figure.axes[1], shown.figure.axes[3]]
    assert [scene["box"] for scene in json.loads(shown.scenes)] == [
        [ax.bbox.x0, shown.figure.bbox.height - ax.bbox.y1, ax.bbox.width, ax.bbox.height]
        for ax in shown.live]
    browser = Browser(shown, monkeypatch)
    lines = [ax.lines[0] for ax in shown.live]
    assert all(line.get_visible() for line in lines) and all(ax._axis3don for ax in shown.live), (
        "drawing for the browser leaves the figure as it was")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    whole = FigureCanvasAgg(two_row_figure())
    whole.draw()
    whole = np.asarray(whole.buffer_rgba())
    for ax in shown.live:                              # where matplotlib drew the 3-D box
        x0, x1 = int(ax.bbox.x0) + 5, int(ax.bbox.x1) - 5
        top, bottom = shown.figure.bbox.height - ax.bbox.y1, shown.figure.bbox.height - ax.bbox.y0
        y0, y1 = int(top) + 25, int(bottom) - 5
        assert (whole[y0:y1, x0:x1, :3] < 250).any(), "matplotlib draws panes and lines there"
        assert (browser.screen[y0:y1, x0:x1, :3] == 255).all(), "the kernel's picture leaves it white"
    flat = shown.figure.axes[0]
    x0, x1 = int(flat.bbox.x0), int(flat.bbox.x1)
    y0, y1 = int(shown.figure.bbox.height - flat.bbox.y1), int(shown.figure.bbox.height - flat.bbox.y0)
    np.testing.assert_array_equal(browser.screen[y0:y1, x0:x1], whole[y0:y1, x0:x1], "the 2-D axes as drawn")
    assert turnable(two_row_figure(live=False)).live == []


class Browser:
    """What static/figure.js sends for a drag, and what it paints from the pictures it gets back.

    ``screen`` is the browser's canvas: each picture (a PNG of a box of pixels, with the box's
    corner) is decoded and put there, as ``figure.js`` does with ``drawImage``.
    """

    def __init__(self, shown, monkeypatch):
        from PIL import Image

        self.shown = shown
        self.pictures, self.events = [], []
        width, height = shown.size
        self.screen = np.zeros((height, width, 4), np.uint8)

        def send(content, buffers=None):
            self.events.append(content["type"])
            if content["type"] == "picture":
                box = np.asarray(Image.open(io.BytesIO(buffers[0])).convert("RGBA"))
                x, y = content["x"], content["y"]
                self.screen[y:y + box.shape[0], x:x + box.shape[1]] = box
                self.pictures.append(box.shape[:2])
            elif content["type"] == "draw":        # WebAgg's draw_idle: figure.js answers at once
                self.send({"type": "draw"})

        monkeypatch.setattr(shown, "send", send)
        self.send({"type": "refresh"})

    def send(self, content):
        self.shown._handle_custom_msg(content, [])

    def mouse(self, kind, x, y, buttons=1):
        self.send({"type": kind, "x": x, "y": y, "button": 0, "buttons": buttons,
                   "modifiers": [], "guiEvent": {}})

    def matplotlib_drawing(self):
        self.shown.canvas.draw()
        return np.asarray(self.shown.canvas.get_renderer().buffer_rgba())


def test_the_first_picture_is_the_whole_figure_and_a_drag_sends_only_what_changed(monkeypatch):
    shown = turnable(two_row_figure(live=False))
    browser = Browser(shown, monkeypatch)
    assert browser.pictures == [(280, 320)], "a new view gets the whole figure"
    np.testing.assert_array_equal(browser.screen, browser.matplotlib_drawing())
    ax = shown.figure.axes[1]                          # the top row's 3-D axes
    height = shown.figure.bbox.height
    cx, cy = (ax.bbox.x0 + ax.bbox.x1) / 2, height - (ax.bbox.y0 + ax.bbox.y1) / 2
    browser.mouse("button_press", cx, cy)
    browser.mouse("motion_notify", cx - 20, cy + 5)
    rows, cols = browser.pictures[-1]
    assert rows * cols < 0.4 * 280 * 320, "only the box that changed is sent"
    assert browser.events[-1] == "moved", "each move is answered, so the browser sends the next"
    browser.mouse("button_release", cx - 20, cy + 5, buttons=0)
    np.testing.assert_array_equal(browser.screen, browser.matplotlib_drawing())
    browser.send({"type": "refresh"})                  # another view of the same figure
    assert browser.pictures[-1] == (280, 320)


def test_reset_view_puts_the_camera_back(monkeypatch):
    shown = turnable(two_row_figure(live=False))
    browser = Browser(shown, monkeypatch)
    ax = shown.figure.axes[1]
    view = (ax.elev, ax.azim, ax.get_xlim3d())
    height = shown.figure.bbox.height
    cx, cy = (ax.bbox.x0 + ax.bbox.x1) / 2, height - (ax.bbox.y0 + ax.bbox.y1) / 2
    browser.mouse("button_press", cx, cy)
    browser.mouse("motion_notify", cx - 30, cy + 20)
    browser.mouse("button_release", cx - 30, cy + 20, buttons=0)
    assert (ax.elev, ax.azim) != view[:2]
    browser.send({"type": "reset"})
    assert (ax.elev, ax.azim, ax.get_xlim3d()) == view
    np.testing.assert_array_equal(browser.screen, browser.matplotlib_drawing())


def test_a_message_the_figure_does_not_know_is_ignored(monkeypatch):
    shown = turnable(two_row_figure())
    browser = Browser(shown, monkeypatch)
    before = list(browser.events)
    browser.send({"type": "toolbar_button", "name": "download"})
    shown._handle_custom_msg("not a dict", [])
    assert browser.events == before


def test_a_dragged_3d_axes_is_redrawn_alone_and_looks_as_matplotlib_draws_it(monkeypatch):
    shown = turnable(two_row_figure(live=False))
    browser = Browser(shown, monkeypatch)
    ax = shown.figure.axes[1]                          # the top row's 3-D axes
    x0, y1, x1, y0 = ax.bbox.x0, ax.bbox.y1, ax.bbox.x1, ax.bbox.y0
    height = shown.figure.bbox.height
    cx, cy = (x0 + x1) / 2, height - (y0 + y1) / 2     # the browser counts y down from the top
    azim = ax.azim
    browser.mouse("button_press", cx, cy)
    browser.pictures.clear()
    browser.events.clear()
    for step in range(1, 6):
        browser.mouse("motion_notify", cx - 4 * step, cy + step)
    assert ax.azim != azim, "the drag turned the axes"
    assert shown.dragged.blits == 5 and len(browser.pictures) == 5, "one picture per move, sent at once"
    assert "draw" not in browser.events, "no full redraw was asked for while dragging"
    blitted = browser.screen.copy()
    full = browser.matplotlib_drawing()
    renderer = shown.canvas.get_renderer()
    # The same picture, but where the dragged axes overlaps a later one (its tick labels over
    # the next row's), the blit draws it on top: matplotlib's order comes back at the release.
    mine = ax.get_tightbbox(renderer)
    overlaps = [mine.intersection(mine, other.get_tightbbox(renderer)) for other in shown.figure.axes[2:]]
    overlaps = [box for box in overlaps if box is not None]
    for row, col in np.argwhere((blitted != full).any(axis=2)):
        x, y = col + 0.5, height - row - 0.5
        assert any(box.x0 - 1 <= x <= box.x1 + 1 and box.y0 - 1 <= y <= box.y1 + 1 for box in overlaps), (
            f"pixel ({col}, {row}) differs from matplotlib's drawing outside any overlap")
    browser.mouse("button_release", cx - 20, cy + 5, buttons=0)
    assert browser.events.count("draw") == 1, "the release asks for the usual full redraw"
    browser.mouse("motion_notify", cx, cy, buttons=0)
    assert shown.dragged.blits == 5


def test_a_press_off_the_3d_axes_or_on_one_that_shares_its_view_keeps_the_full_redraw(monkeypatch):
    shown = turnable(two_row_figure(live=False))
    browser = Browser(shown, monkeypatch)
    flat = shown.figure.axes[0]
    height = shown.figure.bbox.height
    browser.mouse("button_press", flat.bbox.x0 + 5, height - flat.bbox.y1 + 5)
    assert shown.dragged.axes is None
    browser.mouse("button_release", flat.bbox.x0 + 5, height - flat.bbox.y1 + 5, buttons=0)
    top, bottom = shown.figure.axes[1], shown.figure.axes[3]
    top.shareview(bottom)
    browser.mouse("button_press", (top.bbox.x0 + top.bbox.x1) / 2, height - (top.bbox.y0 + top.bbox.y1) / 2)
    assert shown.dragged.axes is None, "a shared view turns the other axes too: full redraws"
