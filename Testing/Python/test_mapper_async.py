"""vtkAmbientFieldVolumeMapper's asynchronous precompute (AsynchronousPrecompute).

An interactive application must stay usable while the field is recomputed: with the
option on and an interactor attached, Render() returns at once (drawing with the previous
field of the same data, or with no ambient term before the first), a repeating interactor
timer polls the worker and calls the interactor's Render() when the field is ready, and a
newer change cancels a running precompute. The event loop is driven by hand here: a
vtkGenericRenderWindowInteractor whose CreateTimerEvent the test answers, then
TimerEvent() calls, as a GUI toolkit's loop would make them.
"""

import time

import numpy as np
import pytest

from vtkmodules.vtkRenderingUI import vtkGenericRenderWindowInteractor

from shadowless import scene as _scene  # noqa: E402

try:  # EGL without DISPLAY, else the X display (scripts/test.sh falls back to Xvfb)
    _scene.require_display()
except _scene.NoDisplayError as _e:
    pytest.fail(f"these tests render through VTK/OpenGL: {_e}", pytrace=False)

from mapper_scenes import Mapper, Scene, grab, image_data, new_mapper, shell_phantom, volume_property

PLATFORM_TIMER = 42
OPACITY_B = ((0, 0.0), (250, 0.0), (500, 0.6), (1000, 1.0))
OPACITY_C = ((0, 0.0), (300, 0.0), (600, 0.2), (1000, 0.5))


class Loop:
    """A hand-driven event loop on a generic interactor attached to the scene's window."""

    def __init__(self, scene):
        self.iren = vtkGenericRenderWindowInteractor()
        self.iren.SetRenderWindow(scene.win)
        self.iren.Enable()
        self.created, self.destroyed, self.renders = [], [], []
        self.iren.AddObserver("CreateTimerEvent", self._create)
        self.iren.AddObserver("DestroyTimerEvent", lambda o, e: self.destroyed.append(1))
        self.iren.AddObserver("RenderEvent", lambda o, e: self.renders.append(1))

    def _create(self, iren, event):
        iren.SetTimerEventPlatformId(PLATFORM_TIMER)
        self.created.append(iren.GetTimerEventDuration())

    def run(self, mapper, timeout=60.0):
        """Fire the timer every 20 ms until the mapper has nothing pending."""
        t0 = time.perf_counter()
        while mapper.IsPrecomputePending():
            assert time.perf_counter() - t0 < timeout, "the precompute never finished"
            time.sleep(0.02)
            self.iren.SetTimerEventPlatformId(PLATFORM_TIMER)
            self.iren.TimerEvent()


def reference(opacity=None, **settings):
    """The synchronous image of the same scene."""
    s = Scene(new_mapper(**settings), image_data(shell_phantom(40)),
              volume_property(opacity) if opacity else None, size=64)
    s.win.Render()
    return grab(s.win)


def async_scene(**settings):
    m = new_mapper(**settings)
    m.AsynchronousPrecomputeOn()
    s = Scene(m, image_data(shell_phantom(40)), size=64)
    return m, s


def set_opacity(prop, nodes):
    op = prop.GetScalarOpacity()
    op.RemoveAllPoints()
    for x, a in nodes:
        op.AddPoint(x, a)


def close(a, b):
    return int(np.abs(a - b).max()) <= 1


def test_off_by_default_and_synchronous_without_an_interactor():
    assert Mapper().GetAsynchronousPrecompute() == 0
    m, s = async_scene()
    s.win.Render()  # no interactor: nothing could poll a worker, so it computes now
    assert m.GetPrecomputeCount() == 1 and not m.IsPrecomputePending()
    assert close(grab(s.win), reference())


def test_render_returns_at_once_and_the_timer_brings_the_field():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    assert m.IsPrecomputePending() and m.GetPrecomputeCount() == 0
    assert loop.created == [100], "the mapper did not start its 100 ms polling timer"
    # Before the first field: no ambient term, i.e. the image of Dim1 = 0.
    assert close(grab(s.win), reference(Dim1=0.0))
    progress = []
    m.AddObserver("ProgressEvent", lambda o, e: progress.append(o.GetProgress()))
    loop.run(m)
    assert m.GetPrecomputeCount() == 1 and m.GetLastErrorText() == ""
    assert loop.renders, "the finished field did not trigger the interactor's Render()"
    assert loop.destroyed, "the polling timer was not destroyed"
    assert progress and all(0.0 <= p <= 1.0 for p in progress)
    # The timer's render drew the finished field: the synchronous image, to the pixel.
    assert close(grab(s.win), reference())
    s.win.Render()  # camera or nothing changed: no new precompute
    assert m.GetPrecomputeCount() == 1 and not m.IsPrecomputePending()


def test_edits_keep_the_stale_field_and_the_latest_wins():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    loop.run(m)
    first = grab(s.win)
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()  # starts B's precompute; draws B's tables with the old field
    assert m.IsPrecomputePending()
    stale = grab(s.win)
    assert not close(stale, first), "the opacity edit did not show before its field"
    set_opacity(s.prop, OPACITY_C)
    s.win.Render()  # cancels B, starts C
    loop.run(m)
    assert m.GetPrecomputeCount() == 2, "the cancelled precompute was counted (or C's was not)"
    assert close(grab(s.win), reference(OPACITY_C))


def test_reverting_an_edit_cancels_its_precompute():
    m, s = async_scene()
    loop = Loop(s)
    s.win.Render()
    loop.run(m)
    original = [(x, a) for x, a in ((0, 0.0), (250, 0.0), (500, 0.3), (1000, 0.9))]
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()
    assert m.IsPrecomputePending()
    set_opacity(s.prop, original)
    s.win.Render()
    assert not m.IsPrecomputePending(), "a precompute for an abandoned state kept running"
    assert m.GetPrecomputeCount() == 1
    assert close(grab(s.win), reference())


def test_wait_cancel_and_delete_while_running():
    m, s = async_scene(NumberOfLights=512)
    Loop(s)
    s.win.Render()
    assert m.IsPrecomputePending()
    assert m.WaitForPrecompute() and m.GetPrecomputeCount() == 1
    assert not m.IsPrecomputePending() and m.GetPrecomputeProgress() == 1.0
    set_opacity(s.prop, OPACITY_B)
    s.win.Render()
    m.CancelPrecompute()
    assert not m.IsPrecomputePending() and m.GetPrecomputeCount() == 1
    set_opacity(s.prop, OPACITY_C)
    s.win.Render()
    assert m.IsPrecomputePending()
    del s, m  # the destructor cancels and joins the worker: no crash, no leak report


# ---- progressive refinement (ProgressiveRefinement, on by default) ---------------------


class Frames:
    """Every frame the window draws: the field stage the mapper read, that field's key and
    the key of the field the frame's state asks for (the mapper's own bookkeeping)."""

    def __init__(self, mapper, scene):
        self.m, self.list = mapper, []
        scene.win.AddObserver("EndEvent", self._record)

    def _record(self, _obj, _event):
        self.list.append((self.m.GetRenderedFieldStage(), self.m.GetRenderedFieldKey(),
                          self.m.GetRequestedFieldKey()))

    def stages(self):
        return [stage for stage, _, _ in self.list]


def token(key, name):
    return next(t for t in key.split() if t.startswith(name + "="))


def check_no_frame_reads_another_tf(mapper, frames):
    """A frame reads the field of its own state (its requested field or that field's coarse
    stage), or, as the documented fallback, a requested field of an earlier state."""
    finished = set()
    for stage, rendered, requested in frames.list:
        if stage == mapper.REQUESTED_FIELD:
            assert rendered == requested
            finished.add(rendered)
        elif stage == mapper.COARSE_FIELD:
            assert rendered == requested.replace("stage=requested", "stage=coarse", 1)
            assert token(rendered, "opacity") == token(requested, "opacity")
        elif stage == mapper.PREVIOUS_FIELD:
            assert rendered in finished, "a fallback frame read a field no frame had finished"
            assert rendered.startswith("stage=requested"), "a coarse stage served as a fallback"
        else:
            assert stage == mapper.NO_FIELD and rendered == ""


def poll_tightly(mapper, scene, timeout=120.0):
    """PollPrecompute() without pauses (as the timer would, only faster), a render after
    each stage it takes: the coarse stage is then seen unless the requested field is done
    before the next poll."""
    t0 = time.perf_counter()
    while mapper.IsPrecomputePending():
        assert time.perf_counter() - t0 < timeout, "the precompute never finished"
        if mapper.PollPrecompute():
            scene.win.Render()


SLOW = dict(NumberOfLights=256, FieldResolutionScale=1.0)  # the requested field: ~150x the coarse


def test_progressive_stages_arrive_in_order_and_the_final_image_is_the_synchronous_one():
    m, s = async_scene(**SLOW)
    assert m.GetProgressiveRefinement() == 1
    Loop(s)
    frames = Frames(m, s)
    s.win.Render()
    poll_tightly(m, s)
    assert frames.stages() == [m.NO_FIELD, m.COARSE_FIELD, m.REQUESTED_FIELD]
    assert m.GetCoarseStageCount() == 1 and m.GetPrecomputeCount() == 1
    assert 0 < m.GetLastCoarseStageSeconds() < m.GetLastPrecomputeSeconds()
    check_no_frame_reads_another_tf(m, frames)
    assert np.array_equal(grab(s.win), reference(**SLOW)), "the final image is not the synchronous one"


def test_the_coarse_frame_is_lit_and_coarser():
    m, s = async_scene(**SLOW)
    Loop(s)
    s.win.Render()
    unlit = grab(s.win)
    while not m.GetCoarseStageCount():
        assert m.IsPrecomputePending()
        m.PollPrecompute()
    s.win.Render()
    coarse = grab(s.win)
    m.WaitForPrecompute()
    s.win.Render()
    final = grab(s.win)
    assert np.abs(coarse.astype(int) - unlit).mean() > 1.0, "the coarse stage added no light"
    assert not np.array_equal(coarse, final), "the coarse stage drew the requested field's image"


def test_a_rapid_sequence_of_edits_ends_on_the_last_edits_field():
    m, s = async_scene(**SLOW)
    loop = Loop(s)
    frames = Frames(m, s)
    s.win.Render()
    poll_tightly(m, s)
    for peak in (0.2, 0.8, 0.3, 0.4):
        set_opacity(s.prop, ((0, 0.0), (250, 0.0), (500, peak), (1000, 0.9)))
        s.win.Render()  # cancels what runs for the previous edit, coarse or requested
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 0.05:  # the coarse stage of some edits arrives
            if m.PollPrecompute():
                s.win.Render()
    loop.run(m)
    assert frames.stages()[-1] == m.REQUESTED_FIELD
    last = frames.list[-1]
    assert last[1] == last[2], "the last frame read another state's field"
    assert m.GetPrecomputeCount() == 2, "a superseded edit's requested field was stored"
    check_no_frame_reads_another_tf(m, frames)
    final = ((0, 0.0), (250, 0.0), (500, 0.4), (1000, 0.9))
    assert np.array_equal(grab(s.win), reference(final, **SLOW))


def test_progressive_off_computes_one_stage():
    m, s = async_scene(**SLOW)
    m.ProgressiveRefinementOff()
    Loop(s)
    frames = Frames(m, s)
    s.win.Render()
    poll_tightly(m, s)
    assert frames.stages() == [m.NO_FIELD, m.REQUESTED_FIELD] and m.GetCoarseStageCount() == 0


def test_a_cutting_plane_change_goes_through_the_coarse_stage():
    from vtkmodules.vtkCommonDataModel import vtkPlane

    m, s = async_scene(**SLOW)
    Loop(s)
    s.win.Render()
    m.WaitForPrecompute()
    frames = Frames(m, s)
    s.win.Render()
    plane = vtkPlane()
    plane.SetOrigin(20.0, 20.0, 20.0)
    plane.SetNormal(1.0, 0.0, 0.0)
    m.AddClippingPlane(plane)  # LightCutFaces on: the cut enters the field key
    s.win.Render()
    assert m.IsPrecomputePending()
    poll_tightly(m, s)
    assert frames.stages() == [m.REQUESTED_FIELD, m.PREVIOUS_FIELD, m.COARSE_FIELD, m.REQUESTED_FIELD]
    assert token(frames.list[-1][1], "cut") != "cut=0", "the plane is not in the field key"
    check_no_frame_reads_another_tf(m, frames)
