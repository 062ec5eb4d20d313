"""3-D views to grab with the mouse: the rotation explorer and turnable matplotlib figures.

Quaternions are scalar-first, ``[w, x, y, z]``, as everywhere in the package; angles in the
code are radians (the explorer *shows* degrees, and reads the angle a student types in degrees).

- :class:`RotationExplorer` (an `anywidget <https://anywidget.dev>`_ drawn with three.js): drag
  the aeroplane (an arcball) and read, live, its quaternion, axis and angle, matrix and Euler
  angles, and its point on the great circle of the unit 3-sphere through 1 and its axis, with
  ``-q`` opposite; type a quaternion, or an axis and an angle, and it goes there; give it a
  second orientation and it draws the slerp path between them.
- :func:`turnable` shows a matplotlib figure as an `ipympl <https://matplotlib.org/ipympl/>`_
  canvas, so its 3-D axes orbit with the mouse, with one PNG of it beside for static viewers.

The browser only renders and reports the drag as a quaternion: every number the explorer shows
is computed here, from the synced state, by :mod:`quatcourse.batch`. Every view is displayed after a PNG
of itself (:class:`StandIn`), so GitHub, nbviewer and ``jupyter nbconvert --to html`` show a
picture where no kernel runs; in a live notebook the PNG goes once the view is drawn.

three.js (MIT licence, ``static/three.LICENSE``) is vendored as its minified ES module build in
``static/three.module.min.js`` and reaches the browser inside the widget's own module: nothing is
loaded from the network, so the course works offline. anywidget comes with this module, which
``import quatcourse`` does not import; ipympl and matplotlib when a figure is made turnable.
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
    page shares it) and handed to the script as ``THREE``; ``static/view.js`` gives it
    ``toThree``, ``drawer`` (the once-per-frame redraw) and ``viewRenderer`` (the WebGL
    renderer every view sets up alike); the script ``export default`` s the
    anywidget ``{render}`` object.

    Parameters
    ----------
    script : pathlib.Path
        A JavaScript file that uses the global name ``THREE``.

    Returns
    -------
    str
        The module's source, for ``anywidget.AnyWidget._esm``.
    """
    three = json.dumps((STATIC / "three.module.min.js").read_text())
    loader = (
        "const THREE = await (globalThis.__quatcourseThree ??= import(URL.createObjectURL(\n"
        f"  new Blob([{three}], {{type: 'text/javascript'}}))));\n"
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


class Turnable(StandIn):
    """A matplotlib figure shown as an ipympl canvas (drag its 3-D axes to orbit), after its PNG.

    Made by :func:`turnable`. Displayed, it writes the PNG (what a viewer without a kernel
    shows; nbval does not compare images), then the canvas; once the browser has drawn the
    canvas (ipympl's ``initialized`` message) the PNG output is emptied (:class:`StandIn`).
    """

    def __init__(self, fig) -> None:
        import matplotlib.pyplot as plt

        self.figure = fig
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png")
        self.png = base64.b64encode(buffer.getvalue()).decode("ascii")
        plt.close(fig)                           # pyplot's own backend must not show it again
        Canvas, FigureManager = _ipympl()
        self.canvas = Canvas(fig)
        self.canvas.syncing_data_url = False     # the PNG is in the output once, not in the widget state too
        self.canvas.header_visible = False
        self.canvas.resizable = False
        self.canvas.toolbar_position = "left"
        self.canvas.pan_zoom_throttle = 20       # ms between moves passed on (ipympl: 33)
        self.manager = FigureManager(self.canvas, 0)
        self.dragged = DraggedAxesRedraw(self.canvas)
        self.canvas.on_msg(lambda _, msg, __: self.drawn() if msg.get("type") == "initialized" else None)

    def _png(self) -> str:
        return self.png

    def _view_bundle(self) -> dict:
        axes3d = sum(ax.name == "3d" for ax in self.figure.axes)
        return {
            "text/plain": f"<figure with {len(self.figure.axes)} axes, {axes3d} to turn with the mouse>",
            "application/vnd.jupyter.widget-view+json": {
                "version_major": 2, "version_minor": 0, "model_id": self.canvas.model_id},
        }


class DraggedAxesRedraw:
    """While a 3-D axes is dragged, redraw that axes alone over a picture of the rest (a blit).

    matplotlib redraws the whole figure for every move of a drag (``Axes3D._on_move`` ends in
    ``canvas.draw_idle()``), and ipympl then sends the whole picture: for the course's figures
    of four axes that is about 75 ms of drawing a picture on this machine, a few pictures a
    second. Instead, at the press on a 3-D axes the figure is drawn once *without* it and
    kept; each move then puts that picture back, draws the one axes on it (about 18 ms) and
    sends only the pixels that changed. The release draws the whole figure as usual, so what
    stays on the screen is matplotlib's own full drawing.

    It steps aside (the usual full redraw) when the toolbar's pan or zoom is on, when the
    press is not on a 3-D axes, and when the axes shares its view with another (``view_init(...,
    share=True)`` would turn that one too).

    Parameters
    ----------
    canvas : ipympl.backend_nbagg.Canvas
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
        if (ax is None or ax.name != "3d" or ax.get_navigate_mode() is not None
                or len(ax._shared_axes["view"].get_siblings(ax)) > 1):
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


def _ipympl():
    """ipympl's canvas and figure manager, leaving pyplot's backend as it was.

    Importing ipympl switches pyplot to its widget backend (which closes pyplot's open figures,
    once, at the first import); every other figure of the course stays a plain inline PNG, so
    the backend is switched back at once.
    """
    import matplotlib
    import matplotlib.pyplot as plt

    backend = matplotlib.get_backend()
    from ipympl.backend_nbagg import Canvas, FigureManager

    if matplotlib.get_backend() != backend:
        plt.switch_backend(backend)
    return Canvas, FigureManager


def turnable(fig) -> Turnable:
    """Show ``fig`` so its 3-D axes turn with the mouse in JupyterLab (ipympl), with a PNG beside.

    Make the figure as usual (``plt.figure``, ``plot.axes3d``, ...) and end the cell with
    ``turnable(fig)`` instead of ``plt.show()``: drag a 3-D axes to orbit the camera, the
    toolbar's house resets the view. Where no kernel runs (GitHub, nbviewer, an HTML export)
    the stored PNG is shown.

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
