"""The figure helpers draw what they say and return what they drew (Agg backend, no display)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from quatcourse import Quaternion, batch, plot  # noqa: E402

QUARTER_Z = Quaternion.from_axis_angle([0, 0, 1], np.pi / 2)


@pytest.fixture
def ax():
    fig = plt.figure()
    yield plot.axes3d(fig.add_subplot(projection="3d"), lim=1.5, title="test")
    plt.close(fig)


def test_as_matrix_accepts_quaternions_arrays_and_matrices():
    expected = QUARTER_Z.to_matrix()
    for rotation in (QUARTER_Z, QUARTER_Z.as_array(), list(QUARTER_Z), expected):
        np.testing.assert_allclose(plot.as_matrix(rotation), expected, atol=1e-15)
    with pytest.raises(ValueError, match="Quaternion, a \\(4,\\) quaternion or a 3x3 matrix"):
        plot.as_matrix(np.eye(4))


def test_axes3d_sets_equal_limits_labels_and_title(ax):
    for get in (ax.get_xlim, ax.get_ylim, ax.get_zlim):
        assert get() == pytest.approx((-1.5, 1.5))
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x", "y", "z")
    assert ax.get_title() == "test"


def test_axes3d_makes_its_own_figure_when_given_none():
    made = plot.axes3d()
    assert made.name == "3d"
    plt.close(made.figure)


def test_draw_frame_returns_and_draws_the_rotated_axes(ax):
    axes = plot.draw_frame(ax, QUARTER_Z, origin=(1.0, 0.0, 0.0), length=0.5)
    np.testing.assert_allclose(axes, 0.5 * QUARTER_Z.to_matrix(), atol=1e-15)
    np.testing.assert_allclose(axes.T @ axes, 0.25 * np.eye(3), atol=1e-15)
    assert len(ax.lines) == 3 and len(ax.texts) == 3
    for line, column in zip(ax.lines, axes.T):
        xs, ys, zs = line.get_data_3d()
        np.testing.assert_allclose([xs[1] - xs[0], ys[1] - ys[0], zs[1] - zs[0]], column, atol=1e-15)
        np.testing.assert_allclose([xs[0], ys[0], zs[0]], [1.0, 0.0, 0.0])
    assert [line.get_color() for line in ax.lines] == list(plot.AXIS_COLOURS)


def test_draw_frame_without_rotation_is_the_world_frame(ax):
    np.testing.assert_array_equal(plot.draw_frame(ax, labels=False), np.eye(3))
    assert len(ax.texts) == 0


def test_draw_object_returns_the_rotated_moved_vertices(ax):
    vertices = plot.draw_object(ax, QUARTER_Z, origin=(0.0, 0.0, 1.0), scale=2.0)
    assert vertices.shape == (5, 3)
    np.testing.assert_allclose(vertices[0], [0.0, 2.0, 1.0], atol=1e-15)  # the nose: +x turned to +y
    plain = plot.draw_object(ax)
    np.testing.assert_allclose(vertices, 2.0 * plain @ QUARTER_Z.to_matrix().T + [0, 0, 1], atol=1e-15)
    assert len(ax.collections) == 2


def test_draw_sphere_path_returns_and_draws_the_points(ax):
    t = np.linspace(0.0, 1.0, 30)
    q = batch.slerp(Quaternion.identity().as_array(), QUARTER_Z.as_array(), t)
    points = batch.rotate(q, [1.0, 0.0, 0.0])
    drawn = plot.draw_sphere_path(ax, points, label="nose")
    np.testing.assert_array_equal(drawn, points)
    np.testing.assert_allclose(np.linalg.norm(drawn, axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(np.array(ax.lines[-1].get_data_3d()).T, points)
    assert ax.lines[-1].get_label() == "nose"
    with pytest.raises(ValueError, match=r"shape \(N, 3\)"):
        plot.draw_sphere_path(ax, points[:, :2])


def test_plot_angular_speed_returns_the_plotted_speeds():
    fig, ax = plt.subplots()
    t = np.linspace(0.0, 1.0, 41)
    q = batch.slerp([1.0, 0, 0, 0], QUARTER_Z.as_array(), t)
    speed = plot.plot_angular_speed(ax, t, q, label="slerp")
    np.testing.assert_allclose(speed, np.pi / 2, rtol=1e-9)
    np.testing.assert_allclose(ax.lines[0].get_ydata(), speed)
    np.testing.assert_allclose(ax.lines[0].get_xdata(), 0.5 * (t[1:] + t[:-1]))
    plt.close(fig)


def test_animate_renders_every_frame_into_one_animated_png():
    drawn = []

    def draw(ax, i):
        drawn.append(i)
        ax.plot([0, i], [0, 1])

    image = plot.animate(draw, 4, fps=10, projection=None)
    assert drawn == [0, 1, 2, 3]
    data = image.data
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"acTL" in data, "an animated PNG carries an animation control chunk"


def test_animate_keeps_every_frames_colours_in_its_one_palette():
    from PIL import Image, ImageSequence

    colours = ["tab:red", "tab:green", "tab:blue", "tab:purple"]     # one new colour per frame

    def draw(ax, i):
        ax.set_axis_off()
        ax.fill([0, 1, 1, 0], [0, 0, 1, 1], color=colours[i])

    shown = Image.open(io.BytesIO(plot.animate(draw, 4, projection=None).data))
    assert shown.n_frames == 4
    for i, frame in enumerate(ImageSequence.Iterator(shown)):
        centre = frame.convert("RGB").getpixel((frame.width // 2, frame.height // 2))
        expected = tuple(round(255 * c) for c in matplotlib.colors.to_rgb(colours[i]))
        assert max(abs(a - b) for a, b in zip(centre, expected)) <= 3, (i, centre, expected)


def test_animate_rotations_plays_the_given_rotations():
    q = batch.slerp([1.0, 0, 0, 0], QUARTER_Z.as_array(), np.linspace(0, 1, 3))
    image = plot.animate_rotations(list(q), fps=5, title="turn")
    assert image.data[:4] == b"\x89PNG" and b"acTL" in image.data


def _pose_figure(angle):
    fig = plt.figure(figsize=(2, 2))
    ax = plot.axes3d(fig.add_subplot(projection="3d"), title=f"{angle:.0f}")
    plot.draw_object(ax, Quaternion.from_axis_angle([0, 0, 1], np.radians(angle)))
    return fig


def test_slider_figure_renders_at_once_and_redraws_when_a_slider_moves():
    calls = []

    def make(a, b):
        calls.append((a, b))
        return _pose_figure(a + b)

    live = plot.slider_figure(make, ("a", 0.0, 90.0, 5.0, 30.0), ("b", -10.0, 10.0, 1.0, 0.0))
    assert calls == [(30.0, 0.0)] and live.png.startswith(b"\x89PNG")
    first = live.png
    live.sliders[1].value = 5.0
    assert calls[-1] == (30.0, 5.0) and live.values == (30.0, 5.0)
    assert live.png != first
    assert not plt.get_fignums(), "every rendered figure is closed"


def test_slider_figure_updates_the_shown_image_in_place(monkeypatch):
    import IPython.display

    shown, updates = [], []

    class Handle:
        def update(self, obj):
            updates.append(obj)

    def fake_display(*objs, display_id=None):
        shown.extend(objs)
        return Handle() if display_id else None

    monkeypatch.setattr(IPython.display, "display", fake_display)
    live = plot.slider_figure(_pose_figure, ("θ", 0.0, 360.0, 15.0, 45.0))
    live._ipython_display_()
    assert isinstance(shown[0], IPython.display.Image) and shown[1] is live.sliders[0]
    live.sliders[0].value = 90.0
    assert len(updates) == 1 and updates[0].data == live.png


@pytest.mark.parametrize("spec", [("t", 0.0, 1.0, 0.1), ("t", 0.0, 1.0, 0.1, 2.0), ("t", 0.0, 1.0, 0.0, 0.5)])
def test_slider_figure_rejects_a_bad_range(spec):
    with pytest.raises(ValueError, match="slider"):
        plot.slider_figure(_pose_figure, spec)


def test_animate_side_by_side_shows_one_caption_per_frame():
    from PIL import Image as PILImage

    frames = [QUARTER_Z, Quaternion.identity()]
    image = plot.animate_side_by_side([frames, frames], ["a", "b"], captions=["t = 0", "t = 1"])
    with PILImage.open(io.BytesIO(image.data)) as png:
        assert png.n_frames == 2
    with pytest.raises(ValueError, match="one caption per frame: 2 frames, 1 captions"):
        plot.animate_side_by_side([frames, frames], ["a", "b"], captions=["t = 0"])
