"""The rig's live twin: it shows what the rig read back, and never holds the control loop up."""

from __future__ import annotations

import base64
import threading
import time

import numpy as np
import pytest

from hardware import Keyframes, Rig, kinematics
from hardware.backends.virtual import VirtualBackend
from hardware.clock import SimulatedClock
from hardware.config import default_config
from hardware.orientation import SimulatedBase
from hardware.twin import Follower, RigTwin
from quatcourse import batch


class FakeRig:
    """Just what a follower reads: the last good reading."""

    def __init__(self):
        self.last_present = None


def test_the_pose_is_the_rigs_kinematics():
    twin = RigTwin(0.7, 0.3, target=[0.0, 2.0, 0.0])
    head = kinematics.quaternion_from_pan_tilt(0.7, 0.3)
    np.testing.assert_allclose(twin.pose["head"], head)
    np.testing.assert_allclose(twin.pose["yoke"], batch.from_axis_angle([0, 0, 1], 0.7))
    np.testing.assert_allclose(twin.pose["sight"], kinematics.boresight(head))
    assert twin.pose["target"] == [0.0, 1.0, 0.0]


def test_a_play_on_the_virtual_rig_leaves_the_twin_where_the_rig_read_itself():
    twin = RigTwin()
    backend = VirtualBackend(default_config(), clock=SimulatedClock())
    with Rig(backend) as rig:
        follower = twin.follow(rig)
        report = rig.play(Keyframes.from_pan_tilt([0.0, 1.0], np.radians([[0, 0], [60, 20]])),
                          progress=follower)
        twin.wait()
        assert (twin.pan, twin.tilt) == (rig.last_present["pan"], rig.last_present["tilt"])
    assert follower.readings == report.steps_sent
    assert 1 <= follower.shown < follower.readings, "an instant run is shown in far fewer poses"


def test_the_twin_follows_rig_track_through_the_same_callback():
    twin, clock = RigTwin(), SimulatedClock()
    with Rig(VirtualBackend(default_config(), clock=clock)) as rig:
        follower = twin.follow(rig)
        rig.track(SimulatedBase("wobble", clock), np.radians([20.0, 10.0]), duration=0.5, progress=follower)
        twin.wait()
        assert (twin.pan, twin.tilt) == (rig.last_present["pan"], rig.last_present["tilt"])
    assert follower.readings > 1 and follower.shown >= 1


def test_a_slow_browser_drops_readings_and_never_blocks_the_loop(monkeypatch):
    twin = RigTwin()
    sending = threading.Event()

    def slow_show(pan, tilt):                      # a send that takes 50 ms
        sending.set()
        time.sleep(0.05)
        twin.pan, twin.tilt = pan, tilt

    monkeypatch.setattr(twin, "show", slow_show)
    rig = FakeRig()
    follower = twin.follow(rig, rate_hz=1000.0)
    worst = 0.0
    for i in range(200):
        rig.last_present = {"pan": 0.001 * i, "tilt": 0.0}
        start = time.perf_counter()
        follower(i + 1, 200)
        worst = max(worst, time.perf_counter() - start)
        if i == 0:
            assert sending.wait(2.0)
        time.sleep(0.001)
    twin.wait()
    assert worst < 0.01, f"a callback took {worst * 1e3:.1f} ms while the twin was sending"
    assert 0.0 < follower.longest_call_s <= worst, "the follower reports its own cost to the loop"
    assert follower.shown <= 200 * 0.002 / 0.05 + 3, "readings were queued, not dropped"
    assert twin.pan == pytest.approx(0.199), "the last reading is always shown"


def test_updates_are_throttled_to_the_display_rate():
    twin, rig = RigTwin(), FakeRig()
    follower = twin.follow(rig, rate_hz=20.0)
    start = time.monotonic()
    for i in range(100):
        rig.last_present = {"pan": 0.0, "tilt": 0.01 * i}
        follower(i + 1, 100)
        time.sleep(0.005)
    twin.wait()
    elapsed = time.monotonic() - start
    assert follower.shown <= elapsed * 20.0 + 2
    assert twin.tilt == pytest.approx(0.99)


def test_the_display_thread_ends_when_the_loop_stops_calling():
    rig = FakeRig()
    rig.last_present = {"pan": 0.1, "tilt": 0.2}
    follower = Follower(RigTwin(), rig, period=0.01)
    follower(1, 10)                                 # a loop that then died
    follower.join(5.0)
    assert not follower._thread.is_alive()


@pytest.mark.parametrize("call, problem", [
    (lambda t: t.show(float("nan"), 0.0), "pan"),
    (lambda t: t.show(0.0, "up"), "tilt"),
    (lambda t: t.aim_at([0.0, 0.0, 0.0]), "target is zero"),
    (lambda t: t.follow(FakeRig(), rate_hz=0.0), "rate_hz must be positive"),
])
def test_bad_input_is_refused_naming_the_problem(call, problem):
    with pytest.raises((ValueError, TypeError), match=problem):
        call(RigTwin())


def test_the_output_is_a_png_then_the_widget():
    twin = RigTwin(np.radians(30.0), np.radians(10.0), target=[1.0, 0.0, 0.0])
    assert base64.b64decode(twin._png()).startswith(b"\x89PNG")
    bundle = twin._view_bundle()
    assert bundle["application/vnd.jupyter.widget-view+json"]["model_id"] == twin.model_id
    assert bundle["text/plain"] == "RigTwin(pan 30.0°, tilt 10.0°, with a target)"
