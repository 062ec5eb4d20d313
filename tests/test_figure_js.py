"""The browser's drawing of a 3-D axes (``quatcourse/static/figure.js``) against matplotlib's own.

A turnable figure's 3-D axes are drawn again in the browser while they turn
(:func:`quatcourse.explorer.live_axes`). That is a second implementation of mplot3d's
projection and of where it puts its panes, grid, axis lines and labels, so it is checked here
against matplotlib itself: the module's own functions run in Node.js (the machine's, as the
browser would run them) on the scene Python sends, for views that exercise every branch
(perspective and orthographic, roll, upside down, seen from below, a box aspect that is not a
cube, off-centre limits), and every point must land within a hundredth of a pixel of where
matplotlib draws it.
"""

from __future__ import annotations

import json
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from mpl_toolkits.mplot3d import proj3d  # noqa: E402

from quatcourse import Quaternion, explorer, plot  # noqa: E402

NODE = shutil.which("node")
pytestmark = pytest.mark.skipif(NODE is None, reason="Node.js runs the browser module here; not installed")

RUNNER = """
import { readFileSync } from "node:fs";
const { projection, boxLayout, itemShapes } = await import(process.argv[2]);
const cases = JSON.parse(readFileSync(0, "utf8"));
const out = cases.map(({ scene, probes }) => {
  const live = { scene, view: [...scene.view], limits: scene.limits };
  const project = projection(live);
  const layout = boxLayout(live, project);
  return {
    probes: probes.map(project),
    panes: layout.panes.map((p) => p.at.map(([x, y]) => [x, y])),
    texts: layout.texts.map(({ text, at: [x, y] }) => [text, x, y]),
    lines: layout.lines.map((l) => l.at.map(([x, y]) => [x, y])),
    order: itemShapes(live, project).map(({ item, depth }) => [item.kind, depth]),
  };
});
process.stdout.write(JSON.stringify(out));
"""


def run_module(cases: list[dict], tmp_path) -> list[dict]:
    module = tmp_path / "figure.mjs"
    module.write_text((explorer.STATIC / "figure.js").read_text())
    runner = tmp_path / "runner.mjs"
    runner.write_text(RUNNER)
    done = subprocess.run([NODE, str(runner), module.as_uri()], input=json.dumps(cases, allow_nan=False),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def pixels(ax, tx, ty) -> np.ndarray:
    """Axes3D 2-D coordinates to canvas pixels from the top left, as the browser counts them."""
    x, y = ax.transData.transform(np.column_stack([tx, ty])).T
    return np.column_stack([x, ax.figure.bbox.height - y])


VIEWS = {
    "the course's default": dict(elev=20, azim=35, roll=0),
    "rolled": dict(elev=30, azim=-60, roll=25),
    "from below": dict(elev=-40, azim=120, roll=0),
    "upside down": dict(elev=135, azim=200, roll=0),
    "orthographic": dict(elev=10, azim=-100, roll=0, ortho=True),
    "flat box": dict(elev=25, azim=60, roll=0, aspect=(4, 2, 1)),
}


def make_axes(view: dict):
    fig = plt.figure(figsize=(6, 4.5), dpi=90)
    fig.add_subplot(1, 2, 1).plot([0, 1], [1, 0])
    ax = fig.add_subplot(1, 2, 2, projection="3d", proj_type="ortho" if view.get("ortho") else "persp")
    ax.set_xlim(-0.5, 2.0)
    ax.set_ylim(-1.2, 1.2)
    ax.set_zlim(0.0, 3.0)
    ax.set_box_aspect(view.get("aspect", (1, 1, 1)))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    q = Quaternion.from_axis_angle([1, 1, 0], 0.7)
    plot.draw_frame(ax, q, origin=(0.5, 0.0, 1.0))
    ax.scatter([0.0, 1.5], [0.5, -0.5], [2.0, 0.5], s=[20, 60])
    ax.view_init(elev=view["elev"], azim=view["azim"], roll=view["roll"])
    fig.canvas.draw()
    return fig, ax


@pytest.fixture(scope="module")
def drawn(tmp_path_factory):
    """Each view: matplotlib's axes, the scene Python sends, and what figure.js makes of it."""
    rng = np.random.default_rng(3)
    axes, cases = [], []
    for view in VIEWS.values():
        fig, ax = make_axes(view)
        probes = rng.uniform([-0.5, -1.2, 0.0], [2.0, 1.2, 3.0], size=(25, 3))
        cases.append({"scene": explorer.live_axes(ax), "probes": probes.tolist()})
        axes.append((ax, probes))
    return list(zip(VIEWS, axes, run_module(cases, tmp_path_factory.mktemp("js"))))


def test_every_axes_of_the_course_kind_is_drawn_in_the_browser(drawn):
    for name, (ax, _), _ in drawn:
        assert explorer.live_axes(ax) is not None, name


def test_points_land_where_matplotlib_projects_them(drawn):
    for name, (ax, probes), js in drawn:
        tx, ty, tz = proj3d.proj_transform(*probes.T, ax.M)
        got = np.asarray(js["probes"])
        np.testing.assert_allclose(got[:, :2], pixels(ax, tx, ty), atol=0.01, err_msg=name)
        np.testing.assert_allclose(got[:, 2], tz, atol=1e-9, err_msg=name)


def test_panes_are_the_ones_matplotlib_draws_for_the_view(drawn):
    for name, (ax, _), js in drawn:
        for axis, pane in zip((ax.xaxis, ax.yaxis, ax.zaxis), js["panes"]):
            mine = pixels(ax, *np.asarray(axis.pane.get_xy())[:4].T)
            np.testing.assert_allclose(np.asarray(pane), mine, atol=0.01, err_msg=f"{name}: {axis.axis_name}")


def test_tick_and_axis_labels_sit_where_matplotlib_puts_them(drawn):
    for name, (ax, _), js in drawn:
        expected = []
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            low, high = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks():
                if tick.label1.get_visible() and low - 1e-9 <= tick.get_loc() <= high + 1e-9:
                    expected.append((tick.label1.get_text(), *tick.label1.get_position()))
            expected.append((axis.label.get_text(), *axis.label.get_position()))
        names = [text for text, _, _ in js["texts"]]
        assert names == [text for text, _, _ in expected], name
        got = np.asarray([(x, y) for _, x, y in js["texts"]])
        want = pixels(ax, [x for _, x, _ in expected], [y for _, _, y in expected])
        np.testing.assert_allclose(got, want, atol=0.01, err_msg=name)


def test_axis_lines_run_along_the_edges_matplotlib_picks(drawn):
    for name, (ax, _), js in drawn:
        for axis, line in zip((ax.xaxis, ax.yaxis, ax.zaxis), js["lines"]):
            xs, ys = axis.line.get_data()
            np.testing.assert_allclose(np.asarray(line), pixels(ax, xs, ys), atol=0.01,
                                       err_msg=f"{name}: {axis.axis_name}")


def test_artists_are_painted_far_to_near(drawn):
    for name, _, js in drawn:
        kinds = [kind for kind, _ in js["order"]]
        # the frame: 3 arrows, 3 tip markers and 3 labels; the scatter: 2 markers
        assert sorted(kinds) == sorted(["line"] * 3 + ["points"] * 5 + ["text"] * 3), name
        depths = [depth for _, depth in js["order"]]
        assert depths == sorted(depths, reverse=True), f"{name}: the farthest first"


def test_an_artist_the_browser_cannot_draw_leaves_the_axes_to_the_kernel():
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(*np.meshgrid([0, 1], [0, 1]), np.zeros((2, 2)))
    assert explorer.live_axes(ax) is not None, "a surface is a polygon collection: drawn here"
    ax.bar3d([0], [0], [0], 1, 1, 1)
    assert explorer.live_axes(ax) is not None
    ax.text(0, 0, 0, "$\\alpha$")
    assert explorer.live_axes(ax) is None, "mathtext is matplotlib's to draw"
    fig2 = plt.figure()
    ax2 = fig2.add_subplot(projection="3d")
    ax2.plot([1, 10], [0, 1], [0, 1])
    ax2.invert_zaxis()
    assert explorer.live_axes(ax2) is None, "an inverted axis"
    assert explorer.live_axes(fig.add_subplot(2, 2, 1)) is None, "a 2-D axes"
    plt.close("all")


def test_markers_keep_their_shape():
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    ax.scatter([0], [0], [0], marker="o")
    ax.scatter([1], [1], [1], marker="*")
    ax.plot([0, 1], [0, 1], [0, 1], marker="s")
    scene = explorer.live_axes(ax)
    markers = [item["marker"] for item in scene["items"] if item["kind"] == "points"]
    assert markers[0] is None, "a circle is drawn as a circle"
    star = np.asarray(markers[1])
    assert len(star) == 11 and np.isclose(star[:, 1].max(), 0.5), "the star's ten corners, unit sized"
    assert np.allclose(np.abs(markers[2]), 0.5), "the square"
    ax.scatter([0], [1], [0], marker="+")
    assert explorer.live_axes(ax) is None, "a marker of strokes is matplotlib's to draw"
    plt.close(fig)


def test_gaps_in_the_data_split_a_line_and_drop_a_marker_and_never_reach_json_as_nan():
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    ax.plot([0, 1, np.nan, 2, 3], [0, 1, 1, 2, 3], [0, 0, 0, 1, 1])
    ax.scatter([0, np.nan, 1], [0, 0, 1], [0, 0, 1])
    scene = explorer.live_axes(ax)
    json.dumps(scene, allow_nan=False)
    lines = [item["points"] for item in scene["items"] if item["kind"] == "line"]
    assert lines == [[[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]], [[2.0, 2.0, 1.0], [3.0, 3.0, 1.0]]]
    (markers,) = [item for item in scene["items"] if item["kind"] == "points"]
    assert markers["points"] == [[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]] and len(markers["sizes"]) == 2
    plt.close(fig)
