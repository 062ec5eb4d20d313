"""Figures for the course: frames, objects, paths on the sphere, angular speed, animations.

The only module of the package that imports matplotlib. Every drawing function *returns the
data it drew* (the frame's axis vectors, the object's vertices, the path's points), so a
notebook can assert something about a figure (the axes are orthonormal, the path stays on the
sphere) even though nbval never compares images.

A ``rotation`` argument may be a :class:`~quatcourse.Quaternion`, a quaternion array of shape
(4,) (scalar first) or a 3x3 matrix. Conventions as in the rest of the package: active
rotations of column vectors, radians.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence

import matplotlib.pyplot as plt
import numpy as np
from numpy.typing import ArrayLike

from . import batch
from .quaternion import Quaternion

__all__ = [
    "as_matrix",
    "draw_gimbal",
    "axes3d",
    "draw_frame",
    "draw_object",
    "draw_sphere",
    "draw_sphere_path",
    "plot_angular_speed",
    "animate",
    "animate_rotations",
    "AXIS_COLOURS",
    "plot_plane_rotation",
    "plot_double_cover",
    "draw_double_cover_circle",
    "draw_rotation_about_axis",
    "animate_side_by_side",
    "plot_angular_velocity",
    "draw_bones",
    "slider_figure",
    "SliderFigure",
]

#: x red, y green, z blue, as in most 3-D tools.
AXIS_COLOURS = ("tab:red", "tab:green", "tab:blue")


def as_matrix(rotation) -> np.ndarray:
    """The 3x3 matrix of a Quaternion, a (4,) quaternion array or a (3, 3) matrix."""
    if isinstance(rotation, Quaternion):
        return rotation.to_matrix()
    arr = np.asarray(rotation, dtype=float)
    if arr.shape == (4,):
        return batch.to_matrix(arr)
    if arr.shape == (3, 3):
        return arr
    raise ValueError(
        f"rotation must be a Quaternion, a (4,) quaternion or a 3x3 matrix, got shape {arr.shape}"
    )


def axes3d(ax=None, lim: float = 1.2, title: str | None = None, view=(20, 35)):
    """A 3-D axes with equal scaling, limits ``[-lim, lim]`` and labelled x, y, z."""
    if ax is None:
        fig = plt.figure(figsize=(4, 4))
        ax = fig.add_subplot(projection="3d")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.view_init(elev=view[0], azim=view[1])
    if title:
        ax.set_title(title)
    return ax


def draw_frame(
    ax,
    rotation=None,
    origin: ArrayLike = (0.0, 0.0, 0.0),
    length: float = 1.0,
    labels: bool = True,
    alpha: float = 1.0,
    style: str = "-",
) -> np.ndarray:
    """Draw the body axes ``R e_x, R e_y, R e_z`` as arrows from ``origin``.

    Returns
    -------
    ndarray, shape (3, 3)
        The drawn axis vectors as columns (``= R`` times ``length``).
    """
    r = np.eye(3) if rotation is None else as_matrix(rotation)
    axes = r * length
    o = np.asarray(origin, dtype=float)
    for i, colour in enumerate(AXIS_COLOURS):
        tip = o + axes[:, i]
        ax.plot(*zip(o, tip), style, color=colour, alpha=alpha, lw=2)
        ax.scatter(*tip, color=colour, alpha=alpha, s=8)
        if labels:
            ax.text(*(o + 1.1 * axes[:, i]), "xyz"[i], color=colour, alpha=alpha)
    return axes


def _plane_mesh() -> tuple[np.ndarray, list[tuple[int, ...]]]:
    """A paper aeroplane pointing along +x with its wings in the x-y plane and a fin up +z."""
    v = np.array(
        [
            [1.0, 0.0, 0.0],  # 0 nose
            [-0.6, 0.7, 0.0],  # 1 left wing tip
            [-0.6, -0.7, 0.0],  # 2 right wing tip
            [-0.4, 0.0, 0.0],  # 3 tail
            [-0.6, 0.0, 0.35],  # 4 fin top
        ]
    )
    faces = [(0, 1, 3), (0, 3, 2), (0, 3, 4)]
    return v, faces


def draw_object(ax, rotation=None, origin: ArrayLike = (0.0, 0.0, 0.0), scale: float = 1.0,
                colour: str = "tab:orange", alpha: float = 0.8) -> np.ndarray:
    """Draw a small aeroplane (nose +x, wings in x-y, fin +z) rotated by ``rotation``.

    Returns
    -------
    ndarray, shape (5, 3)
        The drawn vertices (nose, wing tips, tail, fin top), rotated, scaled and moved.
    """
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    r = np.eye(3) if rotation is None else as_matrix(rotation)
    v, faces = _plane_mesh()
    world = v @ r.T * scale + np.asarray(origin, dtype=float)
    shades = [colour, colour, "tab:gray"]
    ax.add_collection3d(
        Poly3DCollection([world[list(f)] for f in faces], facecolors=shades, edgecolors="k",
                         linewidths=0.5, alpha=alpha)
    )
    return world


def draw_sphere(ax, radius: float = 1.0, alpha: float = 0.08) -> None:
    """A faint wireframe unit sphere for paths of directions to lie on."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 25), np.linspace(0, np.pi, 13))
    ax.plot_wireframe(radius * np.cos(u) * np.sin(v), radius * np.sin(u) * np.sin(v),
                      radius * np.cos(v), color="k", alpha=alpha, lw=0.5)


def draw_sphere_path(ax, points: ArrayLike, label: str | None = None, sphere: bool = True,
                     **style) -> np.ndarray:
    """Draw a path of 3-D points (typically ``R(q(t)) e_x``) on the unit sphere.

    Returns
    -------
    ndarray, shape (N, 3)
        The drawn points, so a notebook can check they have length 1.
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {p.shape}")
    if sphere:
        draw_sphere(ax)
    ax.plot(p[:, 0], p[:, 1], p[:, 2], label=label, **style)
    ax.scatter(*p[0], color="k", s=12)
    ax.scatter(*p[-1], color="k", marker="x", s=20)
    return p


def plot_angular_speed(ax, t: ArrayLike, quaternions: ArrayLike, label: str | None = None,
                       **style) -> np.ndarray:
    """Plot the angular speed (rad per unit of ``t``) along a sampled rotation path.

    Uses :func:`quatcourse.batch.angular_speed`; plotted at the midpoints of the samples.

    Returns
    -------
    ndarray, shape (N - 1,)
        The plotted speeds.
    """
    t = np.asarray(t, dtype=float)
    speed = batch.angular_speed(quaternions, t)
    ax.plot(0.5 * (t[1:] + t[:-1]), speed, label=label, **style)
    ax.set_xlabel("t")
    ax.set_ylabel("angular speed (rad per unit t)")
    return speed


def animate(draw: Callable[[object, int], None], frames: int, *, fps: int = 15,
            size: tuple[float, float] = (3.2, 3.2), dpi: int = 80, projection: str | None = "3d"):
    """An animation stored in the notebook as an animated PNG, so it plays on GitHub too.

    ``draw(ax, i)`` draws frame ``i`` on a fresh axes. The frames are rendered with the Agg
    backend and assembled by Pillow into one APNG of 256 colours (one palette chosen from all the
    frames), shown as an ``image/png`` output (which nbval does not compare, and which GitHub,
    JupyterLab and every browser animate).

    Returns
    -------
    IPython.display.Image
    """
    from IPython.display import Image
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image as PILImage

    images = []
    for i in range(frames):
        fig = Figure(figsize=size, dpi=dpi)
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(projection=projection) if projection else fig.add_subplot()
        draw(ax, i)
        fig.canvas.draw()
        images.append(PILImage.fromarray(np.asarray(fig.canvas.buffer_rgba())).convert("RGB"))
    # One palette of 256 colours for every frame, chosen from all of them (a figure has few
    # colours but many antialiased shades): a third of the size of full-colour frames.
    strip = PILImage.new("RGB", (images[0].width, images[0].height * len(images)))
    for i, image in enumerate(images):
        strip.paste(image, (0, i * image.height))
    palette = strip.quantize(256)
    frames_p = [image.quantize(palette=palette, dither=PILImage.Dither.NONE) for image in images]
    buf = io.BytesIO()
    frames_p[0].save(buf, format="PNG", save_all=True, append_images=frames_p[1:],
                     duration=int(1000 / fps), loop=0, optimize=True)
    return Image(data=buf.getvalue(), format="png")


def animate_rotations(rotations: Sequence, *, fps: int = 15, frame: bool = True,
                      title: str | None = None, trail: bool = True):
    """Animate the aeroplane through a sequence of rotations (quaternions or matrices).

    With ``trail`` the path of the nose so far is drawn on the sphere.
    """
    mats = [as_matrix(r) for r in rotations]
    noses = np.array([m[:, 0] for m in mats])

    def draw(ax, i):
        axes3d(ax, title=title)
        draw_object(ax, mats[i])
        if frame:
            draw_frame(ax, mats[i], length=0.9, labels=False, alpha=0.6)
        if trail:
            ax.plot(*noses[: i + 1].T, color="tab:purple", lw=1)

    return animate(draw, len(mats), fps=fps)


# --- live figures: one slider recipe for every notebook ---------------------------------------


def _png(fig, dpi: int) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


class SliderFigure:
    """A figure redrawn as a PNG whenever one of its sliders moves.

    Built by :func:`slider_figure`; see there. ``sliders`` are the ipywidgets ``FloatSlider``
    objects in the order of the ranges, ``png`` is the image now shown, ``values`` what it
    was drawn for.
    """

    def __init__(self, make_figure: Callable[..., object], ranges: Sequence[tuple], dpi: int):
        from ipywidgets import FloatSlider

        self._make_figure = make_figure
        self._dpi = dpi
        self.sliders = []
        for spec in ranges:
            if len(spec) != 5:
                raise ValueError(
                    f"a slider range is (description, min, max, step, value), got {spec!r}")
            description, lo, hi, step, value = spec
            if not lo <= value <= hi or step <= 0:
                raise ValueError(f"slider {description!r}: need min <= value <= max and step > 0, "
                                 f"got min={lo}, max={hi}, step={step}, value={value}")
            self.sliders.append(FloatSlider(value=value, min=lo, max=hi, step=step,
                                            description=description, continuous_update=False))
        self.values = tuple(s.value for s in self.sliders)
        self.png = _png(make_figure(*self.values), dpi)
        self._handle = None
        for s in self.sliders:
            s.observe(self._redraw, names="value")

    def _redraw(self, change=None) -> None:
        self.values = tuple(s.value for s in self.sliders)
        self.png = _png(self._make_figure(*self.values), self._dpi)
        if self._handle is not None:
            from IPython.display import Image

            self._handle.update(Image(self.png))

    def _ipython_display_(self) -> None:
        from IPython.display import Image, display

        self._handle = display(Image(self.png), display_id=True)
        display(*self.sliders)


def slider_figure(make_figure: Callable[..., object], *ranges: tuple, dpi: int = 72) -> SliderFigure:
    """A static figure with live sliders below it: the one slider recipe of the course.

    ``make_figure(*values)`` draws a new matplotlib figure for the slider values and returns it;
    each range is ``(description, min, max, step, value)``. The figure is rendered to a PNG at
    once (so the stored notebook shows it, on GitHub too) and re-rendered when a slider moves,
    replacing the image in place through a display handle. Nothing is printed from the callback
    (a print there would land in whatever cell ran last, and strict nbval would see it), and
    ``continuous_update=False`` redraws once per release, not per pixel dragged. Nothing waits
    for the slider, so executing the notebook (nbclient, nbval) never stalls.

    Returns
    -------
    SliderFigure
        Shown by being the last expression of a cell (or ``display``).

    Raises
    ------
    ValueError
        For a range that is not ``(description, min, max, step, value)`` with
        ``min <= value <= max`` and ``step > 0``.
    """
    return SliderFigure(make_figure, ranges, dpi)


# --- notebooks 04-06: the complex plane, the double cover, rotation about an axis -------------


def _pi_ticks(ax, stop: float) -> None:
    """Ticks at multiples of pi on the x axis, labelled 0, π, 2π, ..."""
    n = int(np.floor(stop / np.pi + 1e-9))
    ax.set_xticks(np.pi * np.arange(n + 1))
    ax.set_xticklabels(["0", "π"] + [f"{k}π" for k in range(2, n + 1)])


def plot_plane_rotation(ax, points: ArrayLike, angle: float, steps: int = 1) -> np.ndarray:
    r"""Draw a polygon of complex numbers and its images under multiplication by :math:`e^{i\theta}`.

    Polygon ``k`` (``k = 0 .. steps``) is ``points * exp(1j * angle * k)``: multiplying by a
    unit complex number turns the plane about 0 by its angle. The unit circle is drawn dashed;
    the first vertex of each polygon is marked, so the turning can be followed.

    Parameters
    ----------
    ax : matplotlib Axes (2-D)
    points : array-like of complex, shape (N,)
        The vertices of a closed polygon in the complex plane.
    angle : float
        The turn per step, in radians.
    steps : int
        How many turned copies to draw after the original.

    Returns
    -------
    ndarray of complex, shape (steps + 1, N)
        The drawn polygons, the original first.

    Raises
    ------
    ValueError
        If ``points`` is not a 1-D array of at least two numbers.
    """
    z = np.asarray(points, dtype=complex)
    if z.ndim != 1 or len(z) < 2:
        raise ValueError(f"points must be a 1-D array of at least 2 complex numbers, got shape {z.shape}")
    turns = np.exp(1j * angle * np.arange(steps + 1))
    polygons = turns[:, None] * z[None, :]
    circle = np.exp(1j * np.linspace(0.0, 2.0 * np.pi, 200))
    ax.plot(circle.real, circle.imag, "k--", lw=0.8, alpha=0.5)
    cmap = plt.get_cmap("viridis")
    for k, poly in enumerate(polygons):
        closed = np.append(poly, poly[0])
        colour = cmap(k / max(steps, 1))
        label = "$z$" if k == 0 else (rf"$e^{{i{k}\theta}}z$" if k > 1 else r"$e^{i\theta}z$")
        ax.plot(closed.real, closed.imag, "-", color=colour, lw=2, label=label)
        ax.plot(poly[0].real, poly[0].imag, "o", color=colour)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize="small")
    return polygons


def plot_double_cover(ax, angles: ArrayLike, axis: ArrayLike = (0.0, 0.0, 1.0),
                      entry: tuple[int, int] = (0, 0)) -> dict[str, np.ndarray]:
    r"""Plot ``w`` of :math:`q(\theta) = [\cos(\theta/2), \sin(\theta/2)\,\hat n]` and one entry of
    its rotation matrix against the rotation angle :math:`\theta`.

    The matrix entry repeats every :math:`2\pi`; the quaternion only every :math:`4\pi`, and at
    :math:`\theta = 2\pi` it is :math:`-1`: the same rotation (the identity) as :math:`+1`.

    Parameters
    ----------
    ax : matplotlib Axes (2-D)
    angles : array-like, shape (N,)
        Rotation angles in radians (e.g. ``np.linspace(0, 4 * np.pi, 201)``).
    axis : array-like, shape (3,)
        The rotation axis (normalised by :func:`quatcourse.batch.from_axis_angle`).
    entry : (int, int)
        Row and column of the matrix entry to plot.

    Returns
    -------
    dict
        ``"angle"`` (N,), ``"quaternion"`` (N, 4), ``"w"`` (N,) and ``"matrix_entry"`` (N,): the
        plotted data.

    Raises
    ------
    ValueError
        If ``angles`` is not 1-D, or ``axis`` is zero.
    """
    theta = np.asarray(angles, dtype=float)
    if theta.ndim != 1:
        raise ValueError(f"angles must be 1-D, got shape {theta.shape}")
    q = batch.from_axis_angle(axis, theta)
    m = batch.to_matrix(q)[:, entry[0], entry[1]]
    ax.plot(theta, q[:, 0], color="tab:purple", lw=2, label=r"quaternion $w = \cos(\theta/2)$")
    ax.plot(theta, m, color="tab:olive", lw=2, ls="--", label=f"matrix entry $R_{{{entry[0]}{entry[1]}}}$")
    for k in range(1, int(np.floor(theta.max() / (2 * np.pi) + 1e-9)) + 1):
        ax.axvline(2 * np.pi * k, color="k", lw=0.8, ls=":")
    ax.axhline(0.0, color="k", lw=0.5)
    _pi_ticks(ax, float(theta.max()))
    ax.set_xlabel(r"rotation angle $\theta$ (rad)")
    ax.set_ylim(-1.15, 1.15)
    ax.legend(loc="lower left", fontsize="small")
    return {"angle": theta, "quaternion": q, "w": q[:, 0], "matrix_entry": m}


def draw_double_cover_circle(ax, angle: float | None = None, axis_name: str = "n") -> np.ndarray:
    r"""The great circle :math:`q(\theta) = \cos(\theta/2) + \sin(\theta/2)\,\hat n` of the unit
    3-sphere, drawn in its own plane (``w`` across, the ``n`` component up).

    Tick marks every 90 degrees of *rotation* angle show that going once round the circle is two
    full turns; opposite points :math:`q` and :math:`-q` are the same rotation. If ``angle`` is
    given, the points :math:`q(\theta)` and :math:`-q(\theta) = q(\theta + 2\pi)` are marked.

    Parameters
    ----------
    ax : matplotlib Axes (2-D)
    angle : float, optional
        Rotation angle (radians) to mark.
    axis_name : str
        Name of the rotation axis, for the vertical label.

    Returns
    -------
    ndarray, shape (2, 2)
        ``[[w, s], [-w, -s]]``: the marked points ``q`` and ``-q`` (empty, shape (0, 2), without
        ``angle``).
    """
    half = np.linspace(0.0, 2.0 * np.pi, 200)
    ax.plot(np.cos(half), np.sin(half), color="k", lw=1)
    for k in range(8):
        h = k * np.pi / 4
        ax.plot(np.cos(h), np.sin(h), ".", color="k")
        text = "0°\n720°" if k == 0 else f"{90 * k}°"
        ax.annotate(text, (np.cos(h), np.sin(h)), xytext=(1.22 * np.cos(h), 1.22 * np.sin(h)),
                    ha="center", va="center", fontsize="x-small")
    marked = np.empty((0, 2))
    if angle is not None:
        p = np.array([np.cos(angle / 2), np.sin(angle / 2)])
        marked = np.array([p, -p])
        ax.plot(*marked.T, color="tab:purple", lw=1, ls="--")
        ax.plot(*p, "o", color="tab:purple", ms=9)
        ax.plot(*-p, "s", color="tab:orange", ms=9)
        ax.annotate("$q$", p, xytext=(0.72 * p[0], 0.72 * p[1] + 0.08), ha="center",
                    color="tab:purple")
        ax.annotate("$-q$", -p, xytext=(-0.72 * p[0], -0.72 * p[1] + 0.08), ha="center",
                    color="tab:orange")
    ax.set_aspect("equal")
    ax.set_xlim(-1.45, 1.45)
    ax.set_ylim(-1.45, 1.45)
    ax.set_xlabel("$w$")
    ax.set_ylabel(f"${axis_name}$ component")
    return marked


def draw_rotation_about_axis(ax, axis: ArrayLike, angle: float, v: ArrayLike,
                             steps: int = 41) -> dict[str, np.ndarray]:
    r"""Draw a vector turning about an axis: the part along the axis stays, the rest turns.

    With :math:`\hat n` the unit axis, :math:`v_\parallel = (v\cdot\hat n)\hat n` and
    :math:`v_\perp = v - v_\parallel`; the rotation by :math:`\theta` keeps :math:`v_\parallel`
    and turns :math:`v_\perp` by :math:`\theta` in the plane perpendicular to :math:`\hat n`.
    Drawn: the axis (dashed), ``v`` (blue), ``v_par`` (along the axis), ``v_perp`` before and
    after (dotted, from the tip of ``v_par``), the arc of the tip (computed with
    :func:`quatcourse.batch.rotate` at ``steps`` angles from 0 to ``angle``) on the faint full
    circle of a whole turn, and the rotated vector (orange).

    Parameters
    ----------
    ax : 3-D matplotlib Axes (see :func:`axes3d`)
    axis : array-like, shape (3,)
        Non-zero; normalised here.
    angle : float
        Radians.
    v : array-like, shape (3,)
    steps : int
        Points along the arc.

    Returns
    -------
    dict
        ``"axis"`` (3,) unit, ``"v"`` (3,), ``"parallel"`` (3,), ``"perpendicular"`` (3,),
        ``"rotated"`` (3,) and ``"arc"`` (steps, 3): the drawn vectors and path.

    Raises
    ------
    ValueError
        If ``axis`` is zero.
    """
    n = np.asarray(axis, dtype=float)
    length = np.linalg.norm(n)
    if length == 0.0:
        raise ValueError("axis must be non-zero")
    n = n / length
    v = np.asarray(v, dtype=float)
    parallel = np.dot(v, n) * n
    perpendicular = v - parallel
    arc = batch.rotate(batch.from_axis_angle(n, np.linspace(0.0, angle, steps)), v)
    rotated = arc[-1]
    reach = 1.3 * max(np.linalg.norm(v), 1.0)
    ax.plot(*np.array([-reach * n, reach * n]).T, "k--", lw=1, label="axis $n$")
    o = np.zeros(3)
    ax.quiver(*o, *v, color="tab:blue", lw=2, arrow_length_ratio=0.1, label="$v$")
    ax.quiver(*o, *rotated, color="tab:orange", lw=2, arrow_length_ratio=0.1, label="rotated $v$")
    ax.plot(*np.array([o, parallel]).T, color="k", lw=3, label=r"$v_\parallel$ (kept)")
    ax.plot(*np.array([parallel, v]).T, ":", color="tab:blue", lw=1.5, label=r"$v_\perp$ (turned)")
    ax.plot(*np.array([parallel, rotated]).T, ":", color="tab:orange", lw=1.5)
    ax.plot(*arc.T, color="tab:purple", lw=1.5, label="path of the tip")
    circle = batch.rotate(batch.from_axis_angle(n, np.linspace(0.0, 2.0 * np.pi, 91)), v)
    ax.plot(*circle.T, color="tab:purple", lw=0.6, alpha=0.4)
    ax.legend(loc="upper left", fontsize="x-small")
    return {"axis": n, "v": v, "parallel": parallel, "perpendicular": perpendicular,
            "rotated": rotated, "arc": arc}


def draw_gimbal(ax, seq: str, angles: ArrayLike, radii: Sequence[float] = (1.0, 0.78, 0.56),
                body: bool = True, legend: bool = True) -> np.ndarray:
    r"""Draw a three-ring gimbal set to intrinsic Euler angles; return the rings' pivot axes.

    The outer ring turns by ``angles[0]`` about the fixed world axis named by ``seq[0]``; the
    middle ring, hung inside it, turns by ``angles[1]`` about the outer ring's ``seq[1]`` axis;
    the inner ring turns by ``angles[2]`` about the middle ring's ``seq[2]`` axis and carries the
    aeroplane, whose orientation is therefore the intrinsic product
    :math:`R = R_{1}(a_0)\,R_{2}(a_1)\,R_{3}(a_2)`. Each ring is drawn as a circle through its own
    pivots and those of the ring inside it, so at gimbal lock two rings lie in one plane.

    The pivot axes, in world coordinates, are

    .. math:: n_1 = e_{1}, \quad n_2 = R_{1}(a_0)\, e_{2}, \quad n_3 = R_{1}(a_0) R_{2}(a_1)\, e_{3}

    and they are the columns of the matrix that maps angle rates to the world angular velocity,
    :math:`\omega = \dot a_0 n_1 + \dot a_1 n_2 + \dot a_2 n_3`, so they are linearly dependent
    (and ``n_1 = ±n_3``) exactly at gimbal lock.

    Parameters
    ----------
    ax : matplotlib 3-D axes
    seq : str
        An intrinsic (upper-case) sequence such as ``"ZYX"``; a gimbal's rings are nested, so a
        lower-case (extrinsic) sequence raises ``ValueError``.
    angles : array-like, shape (3,)
        Radians, in the order of the letters of ``seq``.
    radii : three floats
        Radii of the outer, middle and inner ring.
    body : bool
        Draw the aeroplane (see :func:`draw_object`) on the inner ring.
    legend : bool
        Label the rings in a legend.

    Returns
    -------
    ndarray, shape (3, 3)
        The unit pivot axes ``n_1, n_2, n_3`` as columns.
    """
    from .euler import parse_sequence

    axes_idx, intrinsic = parse_sequence(seq)
    if not intrinsic:
        raise ValueError(
            f"a gimbal's rings are nested, so use an intrinsic (upper-case) sequence; {seq!r} equals "
            f"{seq[::-1].upper()!r} with the angles reversed"
        )
    a = np.asarray(angles, dtype=float)
    if a.shape != (3,):
        raise ValueError(f"angles must be three numbers, got shape {a.shape}")
    basis = np.eye(3)
    frames = [np.eye(3)]
    for k in range(3):
        step = batch.to_matrix(batch.from_axis_angle(basis[axes_idx[k]], a[k]))
        frames.append(frames[-1] @ step)
    pivots = np.column_stack([frames[k] @ basis[axes_idx[k]] for k in range(3)])
    spare = ({0, 1, 2} - {axes_idx[2], axes_idx[1]}).pop()
    partners = [axes_idx[1], axes_idx[2], spare]
    t = np.linspace(0.0, 2.0 * np.pi, 73)
    outside = [1.25 * radii[0], radii[0], radii[1]]
    for k, name in enumerate(("outer", "middle", "inner")):
        u = frames[k + 1] @ basis[axes_idx[k]]
        v = frames[k + 1] @ basis[partners[k]]
        ring = radii[k] * (np.outer(np.cos(t), u) + np.outer(np.sin(t), v))
        colour = AXIS_COLOURS[axes_idx[k]]
        ax.plot(*ring.T, color=colour, lw=3, label=f"{name} ring: turns about {seq[k]}")
        shaft = np.array([-outside[k] * u, outside[k] * u])
        ax.plot(*shaft.T, "--", color=colour, lw=1)
        ax.scatter(*np.array([radii[k] * u, -radii[k] * u]).T, color="k", s=10)
    if body:
        draw_object(ax, frames[3], scale=0.4)
    if legend:
        ax.legend(loc="upper left", fontsize="x-small")
    return pivots


# --- notebooks 07-09: side-by-side animations, angular velocity, a chain of bones ---------------


def animate_side_by_side(sequences: Sequence[Sequence], titles: Sequence[str], *, fps: int = 12,
                         panel: float = 2.6, dpi: int = 64, trail: bool = True, view=(20, 35),
                         captions: Sequence[str] | None = None, lim: float = 1.2):
    """Animate the aeroplane under several rotation sequences at once, one panel each.

    Each sequence holds 3x3 matrices, quaternions or :class:`~quatcourse.Quaternion` values (see
    :func:`as_matrix`), all of the same length. A 3x3 entry need not be a rotation: a matrix
    ``s R`` draws the aeroplane scaled by ``s``, which is how an un-normalised quaternion
    ``q`` acts in the sandwich ``q v q*`` (``s = |q|^2``). With ``trail`` the whole path of the
    nose is drawn faintly and the part already travelled in colour, so the panels' progress can
    be compared.

    Parameters
    ----------
    sequences : sequence of N sequences of F rotations
        One sequence per panel, all of the same length ``F`` (the number of frames).
    titles : sequence of N str
        One title per panel.
    fps : int
        Frames per second of the animation.
    panel : float
        Width and height of one panel, in inches.
    dpi : int
        Resolution; with ``panel`` it sets the image size (keep notebooks small).
    trail : bool
        Draw the nose's path.
    view : (float, float)
        Elevation and azimuth of the camera, degrees (see :func:`axes3d`).
    captions : sequence of F str, optional
        A line shown above the panels in each frame, such as ``"t = 0.25"``.
    lim : float
        Half-width of each panel's cube (see :func:`axes3d`); smaller zooms in.

    Returns
    -------
    IPython.display.Image
        An animated PNG (see :func:`animate`).

    Raises
    ------
    ValueError
        If the number of titles differs from the number of sequences, the sequences differ
        in length, or there is not one caption per frame.
    """
    mats = [[as_matrix(r) for r in seq] for seq in sequences]
    if len(mats) != len(titles) or len({len(m) for m in mats}) != 1:
        raise ValueError("need one title per sequence and sequences of equal length")
    if captions is not None and len(captions) != len(mats[0]):
        raise ValueError(f"need one caption per frame: {len(mats[0])} frames, {len(captions)} captions")
    noses = [np.array([m[:, 0] for m in seq]) for seq in mats]
    n = len(mats)

    def draw(ax, i):
        fig = ax.figure
        fig.delaxes(ax)
        for k in range(n):
            sub = axes3d(fig.add_subplot(1, n, k + 1, projection="3d"), lim=lim, view=view)
            sub.set_title(titles[k], fontsize=9, pad=0)
            for axis in (sub.xaxis, sub.yaxis, sub.zaxis):
                axis.set_ticklabels([])
                axis.label.set_visible(False)
            draw_object(sub, mats[k][i])
            if trail:
                sub.plot(*noses[k].T, color="0.6", lw=0.8, alpha=0.6)
                sub.plot(*noses[k][: i + 1].T, color="tab:purple", lw=1.5)
        if captions is not None:
            fig.suptitle(captions[i], fontsize=10, y=0.99)
        fig.subplots_adjust(left=0.0, right=1.0, bottom=0.0, top=0.82 if captions is not None else 0.9,
                            wspace=0.0)

    return animate(draw, len(mats[0]), fps=fps, size=(panel * n, panel), dpi=dpi, projection=None)


def plot_angular_velocity(ax, t: ArrayLike, quaternions: ArrayLike, label: str | None = None,
                          components: bool = True, **style) -> np.ndarray:
    """Plot the world-frame angular velocity of a sampled rotation path over ``t``.

    Uses :func:`quatcourse.spline.angular_velocity` (finite differences), plotted at the
    midpoints of the samples: the x, y, z components (thin, in the axis colours) when
    ``components`` is true, and the length (the angular speed) as a thick line.

    Parameters
    ----------
    ax : matplotlib Axes (2-D)
    t : array-like, shape (N,)
        Strictly increasing sample times.
    quaternions : array-like, shape (N, 4)
        Orientations at those times.
    label : str, optional
        Legend label of the length line (default ``|ω|``).
    components : bool
        Also plot the three components.
    **style
        Passed to ``ax.plot`` for the length line.

    Returns
    -------
    ndarray, shape (N - 1, 3)
        The plotted angular velocities, radians per unit of ``t``.
    """
    from .spline import angular_velocity

    t = np.asarray(t, dtype=float)
    omega = angular_velocity(quaternions, t)
    mid = 0.5 * (t[1:] + t[:-1])
    if components:
        for k, colour in enumerate(AXIS_COLOURS):
            ax.plot(mid, omega[:, k], color=colour, lw=1, alpha=0.8, label=f"$\\omega_{'xyz'[k]}$")
    ax.plot(mid, np.linalg.norm(omega, axis=-1), label=label or r"$|\omega|$", lw=2, **style)
    ax.set_xlabel("t")
    ax.set_ylabel("angular velocity (rad per unit t)")
    return omega


def draw_bones(ax, bone_matrices: ArrayLike, offsets: ArrayLike, frames: bool = True,
               colour: str = "tab:brown", frame_length: float = 0.25) -> np.ndarray:
    """Draw a chain of bones by transforming each bone's segment by its 4x4 matrix.

    Bone ``j`` is the segment from its own origin to ``offsets[j]`` in its own frame; the 4x4
    matrix ``M_j`` (see :func:`quatcourse.skeleton.bone_matrices`) carries both ends into the
    world, as a renderer would. With ``frames`` each bone's axes (the columns of ``M_j``'s
    rotation block) are drawn at its start.

    Parameters
    ----------
    ax : 3-D matplotlib Axes
    bone_matrices : array-like, shape (B, 4, 4)
        Bone-to-world transforms.
    offsets : array-like, shape (B, 3)
        Each bone's segment, in its own frame.
    frames : bool
        Draw each bone's axes at its start.
    colour : str
        Colour of the bones.
    frame_length : float
        Length of the drawn axes.

    Returns
    -------
    ndarray, shape (B, 2, 3)
        Each bone's start and end in world coordinates, as drawn.

    Raises
    ------
    ValueError
        If the shapes do not match.
    """
    m = np.asarray(bone_matrices, dtype=float)
    o = np.asarray(offsets, dtype=float)
    if m.ndim != 3 or m.shape[1:] != (4, 4) or o.shape != (len(m), 3):
        raise ValueError(f"need bone_matrices (B, 4, 4) and offsets (B, 3), got {m.shape} and {o.shape}")
    local = np.zeros((len(m), 2, 4))
    local[:, :, 3] = 1.0
    local[:, 1, :3] = o
    ends = np.einsum("bij,bkj->bki", m, local)[..., :3]
    for j, (start, end) in enumerate(ends):
        ax.plot(*np.array([start, end]).T, color=colour, lw=4, solid_capstyle="round")
        ax.scatter(*start, color="k", s=14)
        if frames:
            draw_frame(ax, m[j, :3, :3], origin=start, length=frame_length, labels=False, alpha=0.8)
    ax.scatter(*ends[-1, 1], color="tab:red", s=20, marker="o")
    return ends
