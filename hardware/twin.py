"""The rig's live twin: a 3-D pan-tilt in the notebook that follows the rig while it moves.

>>> from hardware import Rig
>>> twin = RigTwin()
>>> with Rig.open() as rig:
...     report = rig.play(Keyframes.from_pan_tilt([0.0, 0.5], [[0.0, 0.0], [0.4, 0.2]]),
...                       progress=twin.follow(rig))
>>> twin.wait()
>>> round(twin.pan, 2), round(twin.tilt, 2)
(0.4, 0.2)

:meth:`RigTwin.follow` returns the ``progress`` callback that :meth:`hardware.rig.Rig.play` and
:meth:`hardware.rig.Rig.track` call after every step. The callback only notes the rig's
:attr:`~hardware.rig.Rig.last_present` (the joint angles of the last good reading, so on a real
rig the twin shows where the servos *are*, not where they were told to go) and wakes the
twin's display thread; that thread sends at most ``rate_hz`` updates a second to the browser,
always the newest reading. Readings that arrive while an update is being sent, or sooner than
the display rate, are dropped, never queued: the control loop never waits for the notebook.

The view (an anywidget drawn with three.js, vendored: see :mod:`quatcourse.explorer`) shows the
base, the yoke turned by pan, the camera head at ``Rz(pan) Ry(-tilt)``
(:func:`hardware.kinematics.quaternion_from_pan_tilt`), its line of sight ``R x`` and, if set,
the target direction; drag it to orbit the camera. Like the explorer it is displayed after a
PNG of itself for viewers without a kernel (:class:`quatcourse.explorer.StandIn`).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import anywidget
import numpy as np
import traitlets
from numpy.typing import ArrayLike

from quatcourse import batch
from quatcourse._checks import as_number, as_vector3
from quatcourse.explorer import LiveWidget, esm, png_of

from . import kinematics
from .trajectory import Keyframes  # noqa: F401  (the module doctest plays keyframes)

#: Updates a second the display thread sends at most: enough for motion to look smooth.
DISPLAY_RATE_HZ = 30.0
#: The display thread ends after this long without a reading (a loop that stopped by an error).
IDLE_S = 2.0
#: ... and after this long if the loop never calls at all (it failed before its first step).
FIRST_READING_S = 60.0
_Z = (0.0, 0.0, 1.0)


class RigTwin(LiveWidget, anywidget.AnyWidget):
    """A 3-D model of the pan-tilt rig, posed by :meth:`show` or by a running rig (:meth:`follow`).

    Parameters
    ----------
    pan, tilt : float
        Start pose, radians (default 0, 0: looking along world x, level).
    target : array-like, shape (3,), optional
        A direction to draw as the target (any non-zero length; it is normalised).

    Attributes
    ----------
    pan, tilt : float
        The pose shown, radians.
    pose : dict
        What the browser draws, computed here: ``yoke`` (``Rz(pan)``) and ``head``
        (``Rz(pan) Ry(-tilt)``) as ``[w, x, y, z]``, ``sight`` (``R x``), ``target`` (unit vector
        or None), and ``update`` (a count of the poses sent).
    """

    _esm = traitlets.Unicode(esm(Path(__file__).parent / "static" / "twin.js")).tag(sync=True)
    pose = traitlets.Dict().tag(sync=True)

    def __init__(self, pan: float = 0.0, tilt: float = 0.0, target: ArrayLike | None = None,
                 **kwargs) -> None:
        super().__init__(**kwargs)
        self.pan, self.tilt = 0.0, 0.0
        self.target = None
        self.updates = 0
        self._follower: Follower | None = None
        self.aim_at(target)
        self.show(pan, tilt)
        self._listen_for_drawing()

    def aim_at(self, target: ArrayLike | None) -> None:
        """Draw ``target`` (a direction, shape (3,)) as the target, or no target for None."""
        if target is None:
            self.target = None
        else:
            v = np.array(as_vector3(target, "target"))
            length = float(np.linalg.norm(v))
            if length == 0.0:
                raise ValueError("target is zero: give the direction the camera should look along")
            self.target = (v / length).tolist()
        self._send_pose()

    def show(self, pan: float, tilt: float) -> None:
        """Pose the twin at ``pan``, ``tilt`` (radians) and send the pose to the browser.

        Raises
        ------
        ValueError
            If an angle is not a finite number.
        """
        self.pan, self.tilt = as_number(pan, "pan"), as_number(tilt, "tilt")
        self._send_pose()

    def _send_pose(self) -> None:
        head = kinematics.quaternion_from_pan_tilt(self.pan, self.tilt)
        self.updates += 1
        self.pose = {
            "yoke": batch.from_axis_angle(_Z, self.pan).tolist(),
            "head": head.tolist(),
            "sight": kinematics.boresight(head).tolist(),
            "target": self.target,
            "update": self.updates,
        }

    def follow(self, rig, *, rate_hz: float = DISPLAY_RATE_HZ) -> Follower:
        """A ``progress`` callback for ``rig.play`` or ``rig.track`` that keeps the twin on the rig.

        Parameters
        ----------
        rig : hardware.rig.Rig
            Its :attr:`~hardware.rig.Rig.last_present` is what the twin shows.
        rate_hz : float
            Most updates a second sent to the browser (default :data:`DISPLAY_RATE_HZ`).

        Returns
        -------
        Follower
            Pass it as ``progress=``; afterwards it counts ``readings`` and ``shown``.

        Raises
        ------
        ValueError
            If ``rate_hz`` is not a positive number.
        """
        rate_hz = as_number(rate_hz, "rate_hz")
        if rate_hz <= 0.0:
            raise ValueError(f"rate_hz must be positive, got {rate_hz}")
        self.wait()
        self._follower = Follower(self, rig, 1.0 / rate_hz)
        return self._follower

    def wait(self, timeout: float = IDLE_S + 1.0) -> None:
        """Wait until the last :meth:`follow` has shown the rig's final reading (or timed out)."""
        if self._follower is not None:
            self._follower.join(timeout)

    def static_figure(self, fig) -> None:
        """Draw the pose on ``fig`` with matplotlib: the camera's frame, line of sight and target."""
        from quatcourse import plot

        ax = plot.axes3d(fig.add_subplot(projection="3d"), lim=1.1, view=(25, -60),
                         title=f"pan {np.degrees(self.pan):.0f}°, tilt {np.degrees(self.tilt):.0f}°")
        ax.plot([0, 0], [0, 0], [-1.0, 0.0], color="0.4", lw=4)
        plot.draw_frame(ax, np.array(self.pose["head"]), length=0.6)
        ax.plot(*np.stack([np.zeros(3), 1.1 * np.array(self.pose["sight"])]).T, color="tab:purple", lw=2)
        if self.target is not None:
            ax.plot(*(1.1 * np.array(self.target)), "*", color="tab:red", ms=14)

    def _png(self) -> str:
        return png_of(self.static_figure, (4.0, 4.0))

    def _repr_mimebundle_(self, **kwargs) -> dict:
        bundle = super()._repr_mimebundle_(**kwargs)
        bundle = dict(bundle[0] if isinstance(bundle, tuple) else bundle)
        bundle["text/plain"] = (f"RigTwin(pan {np.degrees(self.pan):.1f}°, tilt {np.degrees(self.tilt):.1f}°"
                                f"{', with a target' if self.target is not None else ''})")
        return bundle


class Follower:
    """The callback :meth:`RigTwin.follow` returns: notes readings, shows the newest on a thread.

    Calling it (``follower(done, total)``) costs the control loop a few attribute writes and
    waking an event; it never blocks. The display thread, started with the follower, waits for
    the first reading (at most :data:`FIRST_READING_S`), sends the newest reading at most once
    a ``period``, the final one at ``done == total``, and ends there (or after :data:`IDLE_S`
    without readings).

    Attributes
    ----------
    readings : int
        Times the loop called back.
    shown : int
        Poses sent to the browser; ``readings - shown`` were dropped.
    longest_call_s : float
        The longest time, seconds, a call took: what the twin cost the control loop at most.
    """

    def __init__(self, twin: RigTwin, rig, period: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.twin, self.rig, self.period, self.clock = twin, rig, period, clock
        self.readings = 0
        self.shown = 0
        self.longest_call_s = 0.0
        self._latest: dict[str, float] | None = None
        self._finished = False
        self._wake = threading.Event()
        # Started here, not at the first reading: starting a thread waits for it to run, which
        # on a busy machine took a whole control period (18 ms was measured) inside the loop.
        self._thread = threading.Thread(target=self._run, name="rig-twin", daemon=True)
        self._thread.start()

    def __call__(self, done: int, total: int) -> None:
        start = time.perf_counter()
        self.readings += 1
        self._latest = self.rig.last_present
        self._finished = done >= total
        self._wake.set()
        self.longest_call_s = max(self.longest_call_s, time.perf_counter() - start)

    def _run(self) -> None:
        if not self._wake.wait(FIRST_READING_S):
            return
        due = self.clock()
        while self._wake.wait(IDLE_S):
            self._wake.clear()
            finished = self._finished
            if not finished and self.clock() < due:
                time.sleep(max(0.0, due - self.clock()))
                finished = self._finished
            latest = self._latest
            if latest is not None:
                self.twin.show(latest["pan"], latest["tilt"])
                self.shown += 1
            due = self.clock() + self.period
            if finished:
                return

    def join(self, timeout: float) -> None:
        """Wait for the display thread to end (no-op before the first reading)."""
        if self.readings:
            self._thread.join(timeout)
