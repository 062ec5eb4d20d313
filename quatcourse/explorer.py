"""3-D views to grab with the mouse: the rotation explorer and turnable matplotlib figures.

Quaternions are scalar-first, ``[w, x, y, z]``, as everywhere in the package; angles in the
code are radians (the explorer *shows* degrees, and reads the angle a student types in degrees).

- :class:`RotationExplorer` (an `anywidget <https://anywidget.dev>`_ drawn with three.js): drag
  the aeroplane (an arcball) and read, live, its quaternion, axis and angle, matrix and Euler
  angles, and its point on the great circle of the unit 3-sphere through 1 and its axis, with
  ``-q`` opposite; type a quaternion, or an axis and an angle, and it goes there; give it a
  second orientation and it draws the slerp path between them.
- :func:`turnable` shows a matplotlib figure whose 3-D axes orbit with the mouse, with one PNG of
  it beside for static viewers. The kernel draws the figure with matplotlib's own WebAgg core;
  the 3-D axes made of artists the browser knows (:func:`live_axes`: every one in the course)
  are drawn again in the browser as mplot3d draws them, so they turn at the page's frame rate,
  and any other is redrawn by the kernel while it turns.

The browser only renders and reports the drag as a quaternion: every number the explorer shows
is computed here, from the synced state, by :mod:`quatcourse.batch`. Every view is displayed after a PNG
of itself (:class:`StandIn`), so GitHub, nbviewer and ``jupyter nbconvert --to html`` show a
picture where no kernel runs; in a live notebook the PNG goes once the view is drawn.

three.js (MIT licence, ``static/three.LICENSE``) is vendored as its minified ES module build in
``static/three.module.min.js`` and reaches the browser inside the widget's own module: nothing is
loaded from the network, so the course works offline. anywidget comes with this module, which
``import quatcourse`` does not import; matplotlib when a figure is made turnable.
"""

from __future__ import annotations

import base64
import io
import json
import pathlib
import warnings

import anywidget
import numpy as np
import traitlets
from numpy.typing import ArrayLike

from . import batch
from ._checks import as_quaternions, as_vector3

STATIC = pathlib.Path(__file__).parent / "static"
#: Euler sequence the explorer shows: intrinsic yaw (z), pitch (y), roll (x), as in notebook 02.
EULER_SEQUENCE = "ZYX"
#: Points on the slerp path between the two orientations.
PATH_POINTS = 41


def esm(script: pathlib.Path) -> str:
    """The ES module of a three.js widget: three.js itself, the shared view helpers, the widget's ``script``.

    three.js is imported once per page from a Blob of the vendored module (every widget on the
    page shares it) when the script's ``render`` first calls ``await loadThree()``, which sets
    ``THREE``. Not when the module loads: anywidget gives a widget's module 2 s to load, and
    compiling three.js while JupyterLab opens a notebook and restores its stored widgets took
    longer than that on this two-core machine now and then ("[anywidget] Failed to initialize
    model"); ``render`` has no such limit. ``static/view.js`` gives the script ``toThree``,
    ``drawer`` (the once-per-frame redraw) and ``viewRenderer`` (the WebGL renderer every view
    sets up alike); the script ``export default`` s the anywidget ``{render}`` object.

    Parameters
    ----------
    script : pathlib.Path
        A JavaScript file that uses the name ``THREE`` after ``await loadThree()`` in ``render``.

    Returns
    -------
    str
        The module's source, for ``anywidget.AnyWidget._esm``.
    """
    three = json.dumps((STATIC / "three.module.min.js").read_text())
    loader = (
        "let THREE;\n"
        "async function loadThree() {\n"
        "  THREE ??= await (globalThis.__quatcourseThree ??= import(URL.createObjectURL(\n"
        f"    new Blob([{three}], {{type: 'text/javascript'}}))));\n"
        "}\n"
    )
    return loader + (STATIC / "view.js").read_text() + script.read_text()


def png_of(draw, figsize: tuple[float, float], dpi: int = 80) -> str:
    """A figure drawn by ``draw(fig)`` on matplotlib's Agg canvas, as base64 PNG text.

    The static picture a widget leaves in the notebook for viewers without a kernel; the figure
    is not registered with pyplot, so no backend shows it a second time.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    draw(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return base64.b64encode(buffer.getvalue()).decode("ascii")


class StandIn:
    """A live view shown after a PNG of itself, which stands in for it until a browser draws it.

    Displaying the object writes two outputs: the PNG (what GitHub, nbviewer and
    ``jupyter nbconvert --to html`` show: nbconvert prefers a widget view whose state is stored
    in the notebook, and shows nothing for it without the network, so the picture cannot sit in
    the widget's own bundle) and then the widget view. When the browser reports its first
    drawing (:meth:`drawn`), the PNG output is emptied, so a live notebook shows the view once.
    Subclasses provide ``_view_bundle()`` (the widget view and a short text) and ``_png()``.
    """

    def _ipython_display_(self, **kwargs) -> None:
        from IPython.display import display

        handle = display({"image/png": self._png(), "text/plain": "(a picture of the view below)"},
                         raw=True, display_id=True)
        display(self._view_bundle(), raw=True)
        self.__dict__.setdefault("_stand_ins", []).append(handle)

    def drawn(self) -> None:
        """The browser drew the live view: empty the PNG outputs that stood in for it."""
        for handle in self.__dict__.pop("_stand_ins", []):
            handle.update({"text/plain": ""}, raw=True)


class LiveWidget(StandIn):
    """:class:`StandIn` for an anywidget whose script sends ``{"type": "drawn"}`` once drawn."""

    def _view_bundle(self) -> dict:
        bundle = self._repr_mimebundle_()
        return dict(bundle[0] if isinstance(bundle, tuple) else bundle)

    def _listen_for_drawing(self) -> None:
        self.on_msg(lambda _, content, __: self.drawn() if content == {"type": "drawn"} else None)


def _unit_quaternion(value: ArrayLike, name: str) -> list[float]:
    """``value`` as a normalised ``[w, x, y, z]`` list; ``ValueError`` naming ``name`` if it is not one."""
    q = as_quaternions(value, name)
    if q.shape != (4,):
        raise ValueError(f"{name} must be one quaternion [w, x, y, z], got an array of shape {q.shape}")
    if not np.any(q):
        raise ValueError(f"{name} is zero: a rotation needs a quaternion of non-zero length")
    return [float(c) for c in batch.normalize(q)]


def _numbers(text: str, count: int, what: str) -> list[float]:
    """``count`` numbers from ``text`` (separated by commas or spaces), or ``ValueError``."""
    parts = text.replace(",", " ").replace("°", " ").split()
    if len(parts) != count:
        raise ValueError(f"{what}: type {count} numbers, got {len(parts)}")
    try:
        return [float(p) for p in parts]
    except ValueError:
        raise ValueError(f"{what}: {text!r} is not {count} numbers") from None


class RotationExplorer(LiveWidget, anywidget.AnyWidget):
    """An aeroplane to turn with the mouse, and every way of writing its rotation, live.

    Drag on the aeroplane (an arcball: the point under the pointer follows it round a ball),
    or type a quaternion ``w, x, y, z`` or an axis and angle ``x, y, z, degrees`` in the boxes.
    Beside the view: ``q`` and ``-q``, the axis and angle, the matrix ``R(q)``, the Euler angles
    (intrinsic ZYX, degrees) and ``q`` on the great circle of the unit 3-sphere through ``1`` and
    its axis (``w`` across, the axis component ``|(x, y, z)|`` up), ``-q`` opposite: one rotation,
    two points.

    Parameters
    ----------
    quaternion : array-like, shape (4,)
        Start orientation ``[w, x, y, z]``, any non-zero length (it is normalised); default 1.
    other : array-like, shape (4,), optional
        A second orientation: the explorer draws the nose's slerp path from ``other`` to the
        aeroplane and a ghost aeroplane at ``other``.

    Attributes
    ----------
    quaternion : list of 4 floats
        The orientation, a unit quaternion (synced with the browser). Assigning any non-zero
        quaternion normalises it; a zero, non-finite or wrongly shaped one raises ``ValueError``.
    other : list of 4 floats or None
        The second orientation (normalised likewise), or None for no path.
    readout : dict
        What the panel shows, computed from ``quaternion`` by :mod:`quatcourse.batch`:
        ``q``, ``minus_q``, ``axis`` (None at the identity, where it is undefined),
        ``angle_deg`` (in [0, 180]), ``matrix`` (3 rows), ``euler_deg`` (yaw, pitch, roll),
        ``gimbal_lock`` (bool), ``circle`` (``[w, |(x, y, z)|]``) and ``path`` (nose tips,
        shape (PATH_POINTS, 3), empty without ``other``).
    error : str
        Why the last typed text was refused ("" when it was accepted).

    Examples
    --------
    >>> explorer = RotationExplorer([0.0, 0.0, 0.0, 2.0])
    >>> explorer.quaternion
    [0.0, 0.0, 0.0, 1.0]
    >>> explorer.readout["angle_deg"], explorer.readout["axis"]
    (180.0, [0.0, 0.0, 1.0])
    >>> explorer.type_axis_angle("1, 0, 0, 90")
    >>> [round(c, 4) for c in explorer.quaternion]
    [0.7071, 0.7071, 0.0, 0.0]
    """

    _esm = traitlets.Unicode(esm(STATIC / "explorer.js")).tag(sync=True)
    # Any, not List: the validators below turn whatever array-like arrives into a unit quaternion
    # (or refuse it with a message naming the problem), so assignments need not be lists.
    quaternion = traitlets.Any([1.0, 0.0, 0.0, 0.0]).tag(sync=True)
    other = traitlets.Any(None).tag(sync=True)
    readout = traitlets.Dict().tag(sync=True)
    error = traitlets.Unicode("").tag(sync=True)
    #: What the student typed, sent by the browser: {"kind": "quaternion" or "axis_angle", "text": ...}.
    typed = traitlets.Dict().tag(sync=True)
    #: The aeroplane the course draws (quatcourse.plot), as vertices (5, 3) and triangles.
    mesh = traitlets.Dict().tag(sync=True)

    def __init__(self, quaternion: ArrayLike = (1.0, 0.0, 0.0, 0.0), other: ArrayLike | None = None,
                 **kwargs) -> None:
        from .plot import _plane_mesh

        vertices, faces = _plane_mesh()
        super().__init__(quaternion=quaternion, other=other,
                         mesh={"vertices": vertices.tolist(), "faces": [list(f) for f in faces]}, **kwargs)
        self._update_readout()
        self._listen_for_drawing()

    @traitlets.validate("quaternion")
    def _valid_quaternion(self, proposal) -> list[float]:
        return _unit_quaternion(proposal["value"], "quaternion")

    @traitlets.validate("other")
    def _valid_other(self, proposal) -> list[float] | None:
        value = proposal["value"]
        return None if value is None else _unit_quaternion(value, "other")

    @traitlets.observe("quaternion", "other")
    def _update_readout(self, change=None) -> None:
        q = np.array(self.quaternion)
        axis, angle = batch.to_axis_angle(q)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            euler = batch.to_euler(EULER_SEQUENCE, q)
        path = []
        if self.other is not None:
            along = batch.slerp(np.array(self.other), q, np.linspace(0.0, 1.0, PATH_POINTS))
            path = batch.rotate(along, [1.0, 0.0, 0.0]).tolist()
        self.readout = {
            "q": q.tolist(),
            "minus_q": (-q + 0.0).tolist(),
            "axis": None if angle == 0.0 else axis.tolist(),
            "angle_deg": float(np.degrees(angle)),
            "matrix": batch.to_matrix(q).tolist(),
            "euler_deg": np.degrees(euler).tolist(),
            "gimbal_lock": bool(caught),
            "circle": [float(q[0]), float(np.linalg.norm(q[1:]))],
            "path": path,
        }

    def type_quaternion(self, text: str) -> None:
        """Go to the quaternion typed as ``"w, x, y, z"``; a refusal is kept in :attr:`error`."""
        self.typed = {"kind": "quaternion", "text": text}

    def type_axis_angle(self, text: str) -> None:
        """Go to the rotation typed as ``"x, y, z, angle in degrees"``; refusals as above."""
        self.typed = {"kind": "axis_angle", "text": text}

    @traitlets.observe("typed")
    def _go_to_typed(self, change) -> None:
        kind, text = change["new"].get("kind"), str(change["new"].get("text", ""))
        try:
            if kind == "quaternion":
                self.quaternion = _numbers(text, 4, "quaternion w, x, y, z")
            elif kind == "axis_angle":
                *axis, degrees = _numbers(text, 4, "axis x, y, z and angle in degrees")
                axis = as_vector3(axis, "axis")
                if not any(axis):
                    raise ValueError("the axis is zero: a rotation needs a direction to turn about")
                self.quaternion = batch.from_axis_angle(axis, np.radians(degrees)).tolist()
            else:
                raise ValueError(f"unknown kind of input {kind!r}")
        except ValueError as refused:
            self.error = str(refused)
        else:
            self.error = ""

    def static_figure(self, fig) -> None:
        """Draw the state on ``fig``: the aeroplane, its frame and path; ``q`` and ``-q`` on their circle."""
        from . import plot

        q = np.array(self.quaternion)
        ax = plot.axes3d(fig.add_subplot(1, 2, 1, projection="3d"), lim=1.1, view=(20, 35))
        plot.draw_frame(ax, None, labels=False, alpha=0.35, style="--")
        plot.draw_frame(ax, q)
        plot.draw_object(ax, q, scale=0.8)
        if self.readout["path"]:
            plot.draw_sphere_path(ax, self.readout["path"], sphere=False, color="tab:purple")
        ax.set_title(f"q = [{', '.join(f'{c:.3f}' for c in q)}]", fontsize="small")
        circle = fig.add_subplot(1, 2, 2)
        plot.draw_double_cover_circle(circle, angle=2.0 * np.arctan2(self.readout["circle"][1], q[0]),
                                      axis_name="axis")
        fig.tight_layout()

    def _png(self) -> str:
        return png_of(self.static_figure, (8.0, 3.6))

    def _repr_mimebundle_(self, **kwargs) -> dict:
        bundle = super()._repr_mimebundle_(**kwargs)
        bundle = dict(bundle[0] if isinstance(bundle, tuple) else bundle)
        bundle["text/plain"] = f"RotationExplorer(q = {np.round(self.quaternion, 4).tolist()})"
        return bundle


def _rgba(colour, alpha=None) -> list[float]:
    from matplotlib import colors

    return [round(float(c), 4) for c in colors.to_rgba(colour, alpha)]


def _rgba_rows(rows, count: int) -> list[list[float]]:
    """``count`` RGBA colours from a collection's colour array (one colour for all, or one each)."""
    rows = np.asarray(rows, dtype=float).reshape(-1, 4)
    if len(rows) == 0:
        return []
    return np.round(np.broadcast_to(rows, (count, 4)) if len(rows) == 1 else rows[:count], 4).tolist()


def _points(rows) -> np.ndarray:
    """Points as an (N, 3) float array (:func:`_rounded_and_finite` makes them JSON lists)."""
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def _width(artist) -> float:
    """A collection's (first) line width, in points; 0 when it has none."""
    widths = np.asarray(artist.get_linewidths(), dtype=float).ravel()
    return float(widths[0]) if len(widths) else 0.0


def _dash(artist, width_px: float) -> list[float] | None:
    """A line's dash pattern ``[on, off]`` in pixels, or None for a solid line."""
    import matplotlib as mpl

    style = artist.get_linestyle()
    if style in ("-", "solid"):
        return None
    pattern = {"--": "lines.dashed_pattern", ":": "lines.dotted_pattern",
               "-.": "lines.dashdot_pattern"}.get(style)
    if pattern is None:
        raise _NotLive(f"line style {style!r}")
    scale = width_px if mpl.rcParams["lines.scale_dashes"] else artist.figure.dpi / 72.0
    return [round(d * scale, 2) for d in mpl.rcParams[pattern][:2]]


def _is_3d_artist(artist) -> bool:
    from mpl_toolkits.mplot3d import art3d

    return isinstance(artist, (art3d.Line3D, art3d.Path3DCollection, art3d.Line3DCollection,
                               art3d.Poly3DCollection, art3d.Text3D))


def _marker_shape(path) -> list[list[float]] | None:
    """A marker's outline for ``static/figure.js``: None for a circle (drawn as one), else the
    polygon of its unit-sized path (y up)."""
    from matplotlib.path import Path

    codes = path.codes if path.codes is not None else np.array([])
    if np.isin(codes, (Path.CURVE3, Path.CURVE4)).any():
        circle = Path.unit_circle().vertices * 0.5
        if path.vertices.shape == circle.shape and np.allclose(path.vertices, circle):
            return None
        raise _NotLive("a curved marker other than the circle")
    polygons = path.to_polygons(closed_only=False)
    if len(polygons) != 1:
        raise _NotLive("a marker of several strokes")
    return np.round(polygons[0], 4).tolist()


def _rounded_and_finite(items: list[dict], decimals: int) -> list[dict]:
    """``items`` with their points rounded to ``decimals`` and no NaN left (JSON has none):
    a line is split where matplotlib leaves a gap for one, other items lose those points."""
    kept = []
    for item in items:
        points = np.round(_points(item["points"]), decimals) + 0.0
        finite = np.isfinite(points).all(axis=1)
        if item["kind"] == "line":
            for run in np.split(np.arange(len(points)), np.flatnonzero(~finite)):
                run = run[finite[run]]
                if len(run) > 1:
                    kept.append({**item, "points": points[run].tolist()})
        elif item["kind"] == "points":
            keep = np.flatnonzero(finite)
            kept.append({**item, "points": points[keep].tolist(),
                         "sizes": [item["sizes"][k] for k in keep],
                         "colors": [item["colors"][k] for k in keep]})
        elif finite.all():
            kept.append({**item, "points": points.tolist()})
    return kept


class _NotLive(Exception):
    """An artist :func:`live_axes` does not know: the axes stays drawn by matplotlib."""


def _live_items(ax) -> list[dict]:
    """What ``static/figure.js`` draws for the 3-D artists of ``ax``, in data coordinates."""
    from matplotlib import axis, legend, spines, text
    from matplotlib.collections import LineCollection, PathCollection
    from matplotlib.markers import MarkerStyle
    from mpl_toolkits.mplot3d import art3d

    px = ax.figure.dpi / 72.0                    # points to pixels
    items = []
    for artist in ax.get_children():
        if not artist.get_visible():
            continue
        if isinstance(artist, art3d.Line3D):
            points = np.column_stack([np.asarray(c, dtype=float) for c in artist.get_data_3d()])
            width = artist.get_linewidth() * px
            if artist.get_linestyle() not in ("None", "none", "", " ") and len(points) > 1:
                items.append({"kind": "line", "points": _points(points), "width": round(width, 2),
                              "color": _rgba(artist.get_color(), artist.get_alpha()),
                              "dash": _dash(artist, width)})
            if artist.get_marker() not in (None, "None", "none", "", " "):
                colour = _rgba(artist.get_markerfacecolor(), artist.get_alpha())
                style = MarkerStyle(artist.get_marker())
                items.append({"kind": "points", "points": _points(points),
                              "marker": _marker_shape(style.get_path().transformed(style.get_transform())),
                              "sizes": [round((artist.get_markersize() + artist.get_markeredgewidth()) * px,
                                               2)] * len(points),
                              "colors": [colour] * len(points)})
        elif isinstance(artist, art3d.Path3DCollection):
            points = np.column_stack([np.ma.filled(np.asarray(c, dtype=float), np.nan)
                                      for c in artist._offsets3d])   # matplotlib keeps them there
            # The marker's area in points squared; its edge ("face" colour by default) adds a
            # line width to the diameter.
            diameters = np.sqrt(np.asarray(artist._sizes3d, dtype=float)) + _width(artist)
            sizes = np.broadcast_to(diameters * px, len(points))
            items.append({"kind": "points", "points": _points(points),
                          "marker": _marker_shape(artist.get_paths()[0]),
                          "sizes": np.round(sizes, 2).tolist(),
                          "colors": _rgba_rows(PathCollection.get_facecolor(artist), len(points))})
        elif isinstance(artist, art3d.Line3DCollection):
            segments = [_points(s) for s in artist._segments3d]
            colours = _rgba_rows(LineCollection.get_color(artist), len(segments))
            width = _width(artist) * px
            for segment, colour in zip(segments, colours):
                items.append({"kind": "line", "points": _points(segment), "width": round(width, 2),
                              "color": colour, "dash": None})
        elif isinstance(artist, art3d.Poly3DCollection):
            faces = np.asarray(artist._faces, dtype=float)
            invalid = np.broadcast_to(np.asarray(artist._invalid_vertices, dtype=bool), faces.shape[:2])
            fill = _rgba_rows(artist._facecolor3d, len(faces))
            edge = _rgba_rows(artist._edgecolor3d, len(faces)) or [[0.0, 0.0, 0.0, 0.0]] * len(faces)
            width = _width(artist) * px
            for face, bad, f, e in zip(faces, invalid, fill, edge):
                items.append({"kind": "polygon", "points": _points(face[~bad]), "color": f,
                              "edge": e, "width": round(width, 2)})
        elif isinstance(artist, art3d.Text3D):
            if artist.get_text().strip("$") != artist.get_text() or "\n" in artist.get_text():
                raise _NotLive("mathtext or multi-line text")
            items.append({"kind": "text", "points": [[float(c) for c in artist.get_position_3d()]],
                          "text": artist.get_text(), "color": _rgba(artist.get_color(), artist.get_alpha()),
                          "size": round(artist.get_fontsize() * px, 2),
                          "ha": artist.get_ha(), "va": artist.get_va()})
        elif (artist is ax.patch or isinstance(artist, (spines.Spine, axis.Axis, legend.Legend))
              or type(artist) is text.Text):
            continue                             # the box (figure.js) or 2-D, in the picture
        else:
            raise _NotLive(type(artist).__name__)
    return items


def _axis_scene(ax, which: str, px: float) -> dict:
    """One axis of a 3-D axes for ``static/figure.js``: its ticks, their labels, its label, its pane."""
    axis = getattr(ax, f"{which}axis")
    low, high = sorted(getattr(ax, f"get_{which}lim3d")())
    span = (high - low) * 1e-9
    ticks = [float(t) for t in axis.get_major_locator()() if low - span <= t <= high + span]
    labels = list(axis.get_major_formatter().format_ticks(ticks))
    tick_label = axis.get_major_ticks()[0].label1 if ticks else axis.label
    return {
        "ticks": ticks, "labels": labels,
        "label": axis.get_label_text(), "label_size": round(axis.label.get_fontsize() * px, 2),
        "tick_size": round(tick_label.get_fontsize() * px, 2),
        "tick_ha": tick_label.get_ha(), "tick_va": tick_label.get_va(),
        "pad": float(axis.get_major_ticks()[0].get_pad()) if ticks else 3.5,
        "labelpad": float(axis.labelpad),
        "pane": _rgba(axis.pane.get_facecolor()), "pane_edge": _rgba(axis.pane.get_edgecolor()),
        "grid": _rgba(axis._axinfo["grid"]["color"]),
        "grid_width": round(axis._axinfo["grid"]["linewidth"] * px, 2),
        "line": _rgba(axis._axinfo["axisline"]["color"]),
        "line_width": round(axis._axinfo["axisline"]["linewidth"] * px, 2),
        "tick_width": round(axis._axinfo["tick"]["linewidth"][True] * px, 2),
        "tick_factors": [axis._axinfo["tick"]["inward_factor"], axis._axinfo["tick"]["outward_factor"]],
    }


def live_axes(ax) -> dict | None:
    """A 3-D axes as the browser draws it while it is turned, or None if it cannot be.

    ``static/figure.js`` draws the axes again in the browser, on a 2-D canvas, the way
    ``mplot3d`` does: the same projection (``Axes3D.get_proj``: the box aspect, the eye at
    ``dist`` along the view direction, perspective with the axes' focal length or orthographic),
    the panes, grid, axis lines, ticks and labels on the sides matplotlib picks for the view, and
    the artists painted far to near. So a drag redraws at the browser's frame rate, not the
    kernel's. It knows the artists the course draws: lines (``plot``, with markers),
    ``scatter``, line collections (``quiver``, wireframes), polygon collections and ``text``
    without mathtext. For any other artist, an inverted or non-linear axis or a vertical axis
    other than z it returns None, and the kernel redraws the axes (:class:`DraggedAxesRedraw`).
    Some matplotlib attributes are read from private names (noted where they are); a
    matplotlib that renames them makes every axes fall back, not fail.

    Differences from matplotlib's own drawing: the artists are painted in order of depth each
    (matplotlib sorts collections and patches by depth and draws lines by z-order), a marker
    is filled with its face colour (its edge is the face colour widened, matplotlib's default
    for ``scatter``), dash-dot lines are dashed, and the camera turns like matplotlib's
    ``"azel"`` mouse rotation style (horizontal drags change the azimuth, vertical ones the
    elevation).

    Parameters
    ----------
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D
        Drawn at least once (``Turnable`` saves its PNG first), so its layout is final.

    Returns
    -------
    dict or None
        Plain JSON: the axes' box in figure pixels from the top left, limits, view, projection,
        the three axes' decorations and the items to draw.
    """
    if ax.name != "3d":
        return None
    try:
        if (getattr(ax, "_vertical_axis", 2) != 2
                or any(getattr(ax, f"get_{w}scale")() != "linear" for w in "xyz")
                or any(lo > hi for lo, hi in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()))):
            raise _NotLive("axis layout")
        span = max(hi - lo for lo, hi in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d()))
        # a millionth of the box is far below a pixel, and keeps the notebook's widget state small
        items = _rounded_and_finite(_live_items(ax), int(np.clip(6 - np.ceil(np.log10(span)), 0, 12)))
        fig = ax.figure
        px = fig.dpi / 72.0
        x0, y0, width, height = ax.bbox.bounds
        return {
            "box": [float(x0), float(fig.bbox.height - y0 - height), float(width), float(height)],
            "limits": [list(map(float, ax.get_xlim3d())), list(map(float, ax.get_ylim3d())),
                       list(map(float, ax.get_zlim3d()))],
            "view": [float(ax.elev), float(ax.azim), float(ax.roll)],
            "aspect": [float(a) for a in ax._box_aspect],          # private: no public getter
            "dist": float(ax._dist),                                 # private, as is the focal length
            "focal_length": None if np.isinf(ax._focal_length) else float(ax._focal_length),
            "view_limits": [list(map(float, ax.viewLim.intervalx)), list(map(float, ax.viewLim.intervaly))],
            "axis_on": bool(ax._axis3don), "grid_on": bool(ax._draw_grid),     # private
            "points_per_pixel": 1.0 / px,
            "axes": [_axis_scene(ax, w, px) for w in "xyz"],
            "items": items,
        }
    except (_NotLive, AttributeError, KeyError, IndexError, TypeError, ValueError):
        return None


class Turnable(LiveWidget, anywidget.AnyWidget):
    """A matplotlib figure in a small canvas widget (drag a 3-D axes to orbit it), after its PNG.

    Made by :func:`turnable`. The kernel does all the drawing with matplotlib's own WebAgg core
    (``FigureCanvasWebAggCore``, which the ``webagg`` backend and ipympl are built on): the
    browser's mouse events become matplotlib's, so ``Axes3D`` turns its camera as in any
    window, and each new picture goes to the browser as a PNG of the box of pixels that
    changed (:meth:`send_picture`). ``static/figure.js`` only paints those and reports the mouse.

    The 3-D axes :func:`live_axes` can describe (:attr:`live`) are left out of the kernel's
    picture and drawn by the browser instead, from :attr:`scenes`, so they turn at the page's
    frame rate: matplotlib takes tens of milliseconds to draw one 3-D axes, too slow for a drag
    that feels physical. Any other 3-D axes is redrawn by the kernel while dragged. A live axes
    turns in the browser only: the kernel's ``Axes3D`` keeps the view it was made with.

    Why not ipympl's canvas, which is the same core: its frontend (0.10) re-encodes the whole
    canvas (``toDataURL``) for every picture it receives, about 43 ms for an 800 x 700 figure in
    headless Chromium here, and that alone held a drag to a few pictures a second. This
    frontend decodes each picture off the page's main thread and keeps at most two moves on
    their way to the kernel, so the page never falls behind.

    Displayed, it writes the PNG (what a viewer without a kernel shows; nbval does not compare
    images), then the widget; once the browser has painted its first picture the PNG output is
    emptied (:class:`StandIn`). While a 3-D axes the kernel draws is dragged, only that axes is
    redrawn (:class:`DraggedAxesRedraw`). "reset view" puts every 3-D axes back as it was made.
    The figure belongs to the widget from then on: its ``draw`` leaves the live axes' artists
    out (their titles and legends stay), so save it before making it turnable.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
    canvas : matplotlib.backends.backend_webagg_core.FigureCanvasWebAggCore
    dragged : DraggedAxesRedraw
    live : list of Axes3D
        The 3-D axes the browser draws.
    pictures : int
        Pictures sent to the browser.
    """

    _esm = (STATIC / "figure.js").read_text()
    #: The figure's size in pixels, ``[width, height]``.
    size = traitlets.List(traitlets.Int(), [0, 0]).tag(sync=True)
    #: Per 3-D axes, what the browser draws of it (:func:`live_axes`), or null where the kernel
    #: does: a JSON list, kept as one string so a saved notebook holds it on one line (its
    #: writer would put every number of a nested list on a line of its own).
    scenes = traitlets.Unicode("[]").tag(sync=True)
    #: Messages from the browser handed to matplotlib's WebAgg core; any other is ignored.
    FROM_BROWSER = frozenset({"button_press", "button_release", "motion_notify", "draw", "refresh"})

    def __init__(self, fig) -> None:
        import matplotlib.pyplot as plt
        from matplotlib.backends.backend_webagg_core import FigureCanvasWebAggCore, FigureManagerWebAgg

        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
        self.png = base64.b64encode(buffer.getvalue()).decode("ascii")
        plt.close(fig)                           # pyplot's own backend must not show it again
        self.figure = fig
        self.canvas = FigureCanvasWebAggCore(fig)
        self._views = [(ax, ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d(), ax.elev, ax.azim, ax.roll)
                       for ax in fig.axes if ax.name == "3d"]
        scenes = [live_axes(ax) for ax, *_ in self._views]
        self.live = [ax for (ax, *_), scene in zip(self._views, scenes) if scene is not None]
        super().__init__(size=list(self.canvas.get_width_height()),
                         scenes=json.dumps(scenes, allow_nan=False, separators=(",", ":")))
        self.manager = FigureManagerWebAgg(self.canvas, 0)
        self.manager.add_web_socket(self)        # WebAgg's messages go out through send_json
        self.manager.refresh_all = self.send_picture   # and its pictures are made here
        self._last = None
        self.pictures = 0
        fig.draw = self._draw_without_live_axes(fig.draw)
        self.dragged = DraggedAxesRedraw(self.canvas)
        self.on_msg(self._from_browser)

    def _draw_without_live_axes(self, draw):
        """``Figure.draw`` leaving out what the browser draws of the live axes (their titles and
        legends stay in the picture)."""
        def without(renderer):
            hidden = [a for ax in self.live for a in ax.get_children()
                      if a.get_visible() and _is_3d_artist(a)]
            axis_on = [ax for ax in self.live if ax._axis3don]     # private; set_axis_off sets it
            for artist in hidden:
                artist.set_visible(False)
            for ax in axis_on:
                ax.set_axis_off()
            try:
                draw(renderer)
            finally:
                for artist in hidden:
                    artist.set_visible(True)
                for ax in axis_on:
                    ax.set_axis_on()
        return without

    def send_json(self, content: dict) -> None:
        """WebAgg's message to its browser (``draw``, ``figure_label``, ...), passed on."""
        self.send(content)

    def send_binary(self, data: bytes) -> None:
        """Unused: WebAgg's whole-figure diffs are replaced by :meth:`send_picture`."""
        raise NotImplementedError("Turnable sends its pictures with send_picture()")

    def send_picture(self) -> None:
        """Send the pixels that changed since the last picture: a PNG of their bounding box.

        WebAgg's own picture is the whole figure with the unchanged pixels made transparent,
        PNG-encoded at zlib's default level: about 26 ms for 800 x 700 here, more than
        redrawing the dragged axes. Cropped to what changed and encoded at level 1 it is a
        few milliseconds. The first picture for a browser (after its ``refresh``), and any
        after the figure changed size, is the whole figure.
        """
        from PIL import Image

        pixels = np.asarray(self.canvas.get_renderer().buffer_rgba())
        now = pixels.view(np.uint32)[..., 0]
        height, width = now.shape
        if self._last is None or self._last.shape != now.shape:
            if self.size != [width, height]:
                self.size = [width, height]
            x0, y0, x1, y1 = 0, 0, width, height
        else:
            changed = now != self._last
            rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
            if not rows.size:
                return
            x0, y0, x1, y1 = int(cols[0]), int(rows[0]), int(cols[-1]) + 1, int(rows[-1]) + 1
        self._last = now.copy()
        with io.BytesIO() as png:
            Image.fromarray(pixels[y0:y1, x0:x1]).save(png, format="png", compress_level=1)
            self.send({"type": "picture", "x": x0, "y": y0}, buffers=[png.getvalue()])
        self.pictures += 1

    def _from_browser(self, _, content, buffers) -> None:
        kind = content.get("type") if isinstance(content, dict) else None
        if kind == "drawn":
            self.drawn()
        elif kind == "reset":
            self.reset_view()
        elif kind in self.FROM_BROWSER:
            if kind == "refresh":
                self._last = None                # a new view: its first picture is whole
            self.manager.handle_json(content)
            if kind == "motion_notify":
                self.send({"type": "moved"})     # the browser may send the next move

    def reset_view(self) -> None:
        """Every 3-D axes the kernel draws back to the camera and limits it had when the figure
        was made (the browser resets the live ones, whose view the kernel never changes)."""
        kernel_drawn = [view for view in self._views if view[0] not in self.live]
        for ax, xlim, ylim, zlim, elev, azim, roll in kernel_drawn:
            ax.set_xlim3d(xlim)
            ax.set_ylim3d(ylim)
            ax.set_zlim3d(zlim)
            ax.view_init(elev=elev, azim=azim, roll=roll)
        if kernel_drawn:
            self.canvas.draw()

    def _png(self) -> str:
        return self.png

    def _repr_mimebundle_(self, **kwargs) -> dict:
        bundle = super()._repr_mimebundle_(**kwargs)
        bundle = dict(bundle[0] if isinstance(bundle, tuple) else bundle)
        axes3d = len(self._views)
        bundle["text/plain"] = f"<figure with {len(self.figure.axes)} axes, {axes3d} to turn with the mouse>"
        return bundle


class DraggedAxesRedraw:
    """While a 3-D axes is dragged, redraw that axes alone over a picture of the rest (a blit).

    matplotlib redraws the whole figure for every move of a drag (``Axes3D._on_move`` ends in
    ``canvas.draw_idle()``), and WebAgg then sends the whole picture: for the course's figures
    of four axes that is about 75 ms of drawing a picture on this machine, a few pictures a
    second. Instead, at the press on a 3-D axes the figure is drawn once *without* it and
    kept; each move then puts that picture back, draws the one axes on it (about 18 ms) and
    sends only the pixels that changed. The release draws the whole figure as usual, so what
    stays on the screen is matplotlib's own full drawing.

    It steps aside (the usual full redraw) when the press is not on a 3-D axes, and when the
    axes shares its view with another (``shareview``: the drag turns that one too). There is
    no toolbar, so no pan or zoom mode to step aside for.

    Parameters
    ----------
    canvas : matplotlib.backends.backend_webagg_core.FigureCanvasWebAggCore
        Its ``draw_idle`` is wrapped; the press and release are ``mpl_connect`` ed.

    Attributes
    ----------
    axes : mpl_toolkits.mplot3d.axes3d.Axes3D or None
        The axes being dragged, None between drags.
    blits : int
        Pictures sent by redrawing the dragged axes alone (counted for the tests).
    """

    def __init__(self, canvas) -> None:
        self.canvas = canvas
        self.axes = None
        self.background = None
        self.blits = 0
        self._full_draw_idle = canvas.draw_idle
        canvas.draw_idle = self.draw_idle
        canvas.mpl_connect("button_press_event", self._press)
        canvas.mpl_connect("button_release_event", self._release)

    def _press(self, event) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        ax = event.inaxes
        if ax is None or ax.name != "3d" or len(ax._shared_axes["view"].get_siblings(ax)) > 1:
            return
        figure = self.canvas.figure
        ax.set_visible(False)
        try:
            FigureCanvasAgg.draw(self.canvas)   # into the buffer only: nothing is sent
            self.background = self.canvas.copy_from_bbox(figure.bbox)
        finally:
            ax.set_visible(True)
        figure.draw_artist(ax)                  # the buffer is the whole picture again
        self.axes = ax

    def _release(self, event) -> None:
        if self.axes is not None:
            self.axes = self.background = None
            self._full_draw_idle()

    def draw_idle(self) -> None:
        """The dragged axes redrawn over the kept picture and sent; otherwise a full redraw."""
        if self.axes is None:
            self._full_draw_idle()
            return
        self.canvas.restore_region(self.background)
        self.canvas.figure.draw_artist(self.axes)
        self.canvas.blit(self.canvas.figure.bbox)
        self.blits += 1


def turnable(fig) -> Turnable:
    """Show ``fig`` so its 3-D axes turn with the mouse in JupyterLab, with a PNG beside.

    Make the figure as usual (``plt.figure``, ``plot.axes3d``, ...) and end the cell with
    ``turnable(fig)`` instead of ``plt.show()``: drag a 3-D axes with the left button to orbit
    the camera (the right button zooms), and "reset view" puts it back. The 3-D axes the
    browser can draw itself (:func:`live_axes`: the course's all are) turn at the page's frame
    rate; any other is redrawn by the kernel. Where no kernel runs (GitHub, nbviewer, an HTML
    export) the stored PNG is shown.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    Turnable
        Displayed as the last expression of a cell (or with ``IPython.display.display``).

    Raises
    ------
    TypeError
        If ``fig`` is not a matplotlib figure.
    """
    from matplotlib.figure import Figure

    if not isinstance(fig, Figure):
        raise TypeError(f"turnable() takes a matplotlib Figure, got {type(fig).__name__}")
    return Turnable(fig)
