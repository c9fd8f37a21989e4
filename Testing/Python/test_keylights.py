"""Key lights (issue 13): the mapper lights the volume with the renderer's vtkLights, each
with a shadow volume recomputed only when its direction relative to the volume, the opacity
or the data change; Shade and the transmitted readings; the shader against the CPU caster.
"""

import pathlib

import numpy as np
import pytest

from vtkmodules.vtkRenderingCore import vtkLight

from shadowless import core

from mapper_scenes import Mapper, Scene, image_data, new_mapper, shell_phantom, volume_property

CT = pathlib.Path(__file__).resolve().parents[2] / ".cache" / "data" / "lung1_image.nrrd"


def scene_light(direction, intensity=1.0, color=(1.0, 1.0, 1.0), kind="scene"):
    light = vtkLight()
    getattr(light, {"scene": "SetLightTypeToSceneLight", "camera": "SetLightTypeToCameraLight",
                    "head": "SetLightTypeToHeadlight"}[kind])()
    light.SetPositional(False)
    light.SetFocalPoint(0.0, 0.0, 0.0)
    light.SetPosition(*direction)
    light.SetIntensity(intensity)
    light.SetDiffuseColor(*color)
    return light


def lit_scene(lights, **settings):
    m = new_mapper(KeyLights=1, Dim1=0.3, Dim2=0.2, **settings)
    s = Scene(m, image_data(shell_phantom(32), origin=(-16, -16, -16)))
    for light in lights:
        s.ren.AddLight(light)
    return s


def diff_stats(a, b):
    d = np.abs(a[..., :3] - b[..., :3])
    return d.mean(), np.percentile(d, 99)


def test_defaults_and_property():
    m = Mapper()
    assert m.GetKeyLights() == 0, "off by default (docs/core.md, Key lights)"
    m.KeyLightsOn()
    assert m.GetKeyLights() == 1
    assert m.GetTransmittedReading() == m.HEADLIGHT
    m.SetTransmittedReadingToLambert()
    assert m.GetTransmittedReading() == m.LAMBERT
    assert "KeyLights: 1" in str(m) and "TransmittedReading: lambert" in str(m)


def test_scene_lights_never_recompute_on_camera_moves():
    s = lit_scene([scene_light((0.3, 1.0, 0.2))])
    first = s.render()
    assert s.mapper.GetShadowComputeCount() == 1 and not s.mapper.GetLastErrorText()
    for _ in range(3):
        s.ren.GetActiveCamera().Azimuth(25)
        s.ren.ResetCameraClippingRange()
        s.render()
    assert s.mapper.GetShadowComputeCount() == 1, "a scene light's shadow does not follow the camera"
    assert s.mapper.GetPrecomputeCount() == 1
    # The opacity changes: the shadow (and the field) are recomputed once.
    s.prop.GetScalarOpacity().AddPoint(600, 0.6)
    s.render()
    assert s.mapper.GetShadowComputeCount() == 2
    # A colour-only edit changes neither.
    s.prop.GetRGBTransferFunction().AddRGBPoint(700, 0.2, 0.9, 0.2)
    s.render()
    assert s.mapper.GetShadowComputeCount() == 2
    assert first[..., 3].max() > 100


def test_camera_lights_follow_the_camera():
    s = lit_scene([scene_light((1.0, 1.0, 1.0), kind="camera")])
    s.render()
    assert s.mapper.GetShadowComputeCount() == 1
    s.ren.GetActiveCamera().Azimuth(30)
    s.render()
    assert s.mapper.GetShadowComputeCount() == 2, "a camera light's shadow is swept again"
    assert s.mapper.GetLastShadowSeconds() > 0.0
    s.render()
    assert s.mapper.GetShadowComputeCount() == 2, "an unchanged camera sweeps nothing"
    assert s.mapper.GetLastShadowSeconds() == 0.0


def test_headlight_needs_no_sweep_and_lights_the_volume():
    s = lit_scene([])  # the renderer creates its automatic headlight
    lit = s.render()
    assert s.mapper.GetShadowComputeCount() == 0, "a headlight's shadow is the ray's 1 - A"
    s.mapper.KeyLightsOff()
    unlit = s.render()
    assert lit[..., :3].mean() > unlit[..., :3].mean() + 5, "the headlight adds its light"


def test_switched_off_lights_and_key_lights_off_add_nothing():
    light = scene_light((0.0, 1.0, 0.0))
    s = lit_scene([light])
    light.SwitchOff()
    s.ren.AddLight(scene_light((0.0, 0.0, 1.0), intensity=0.0))
    off = s.render()
    assert s.mapper.GetShadowComputeCount() == 0
    s.mapper.KeyLightsOff()
    assert np.array_equal(off, s.render())


@pytest.mark.parametrize("shade", [False, True])
@pytest.mark.parametrize("reading", ["HEADLIGHT", "SCHLICK", "LAMBERT"])
def test_gpu_matches_cpu_with_key_lights(shade, reading):
    # A headlight and two coloured scene lights, on a volume with a placement.
    s = lit_scene([scene_light((0.0, 0.0, 1.0), 0.6, kind="head"),
                   scene_light((1.0, 0.6, 0.3), 0.7, (1.0, 0.8, 0.6)),
                   scene_light((-0.5, -1.0, 0.4), 0.4, (0.6, 0.7, 1.0))],
                  TransmittedReading=getattr(Mapper, reading))
    s.prop.SetShade(1 if shade else 0)
    s.volume.RotateZ(20)
    s.volume.SetScale(1.2, 1.0, 0.9)
    s.ren.ResetCamera()
    gpu = s.render()
    s.mapper.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"shade {shade} {reading}: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255")
    assert gpu[..., 3].max() > 100 and not s.mapper.GetLastErrorText()
    assert mean <= 2.0 and p99 <= 8.0
    assert s.mapper.GetShadowComputeCount() == 2, "two scene lights, swept once each, for both backends"
    s.mapper.KeyLightsOff()
    assert diff_stats(cpu, s.render())[0] > 2.0, "the key lights are in both images"


def test_shade_changes_the_image():
    s = lit_scene([scene_light((1.0, 0.6, 0.3))])
    flat = s.render()
    s.prop.ShadeOn()
    shaded = s.render()
    assert diff_stats(flat, shaded)[0] > 1.0
    assert s.mapper.GetShadowComputeCount() == 1, "Shade does not resweep"


def test_ct_with_a_headlight_two_scene_lights_and_a_camera_light():
    from shadowless.io import read_volume

    if not CT.exists():
        pytest.fail(f"{CT} is missing: run scripts/fetch_data.sh")
    ct, spacing, origin = read_volume(str(CT))
    ct = np.ascontiguousarray(ct[:, ::4, ::4])  # 128 x 128 x 48: seconds, not minutes
    spacing = (4 * spacing[0], 4 * spacing[1], spacing[2])
    lo, hi = core.finite_range(ct)
    opacity, color = core.preset("ct-bone", lo, hi)
    m = new_mapper(KeyLights=1, Dim1=0.4, Dim2=0.2)
    s = Scene(m, image_data(ct, spacing, origin), prop=volume_property(
        opacity=[tuple(p) for p in opacity], color=[tuple(c) for c in color]), azimuth=20, elevation=-80)
    s.prop.SetScalarOpacityUnitDistance(1.0)
    centre = s.volume.GetCenter()
    for d in [(1.0, -0.5, 0.8), (-1.0, -0.8, -0.2)]:
        light = scene_light(d, 0.5)
        light.SetFocalPoint(*centre)
        light.SetPosition(*np.add(centre, d))
        s.ren.AddLight(light)
    s.ren.AddLight(scene_light((0, 0, 1), 0.4, kind="head"))
    s.ren.AddLight(scene_light((1, 1, 1), 0.3, kind="camera"))  # on its own, coarser grid
    gpu = s.render()
    s.mapper.SetRenderBackendToCPU()
    cpu = s.render()
    mean, p99 = diff_stats(gpu, cpu)
    print(f"CT: mean |GPU - CPU| {mean:.3f}/255, p99 {p99:.1f}/255")
    assert gpu[..., 3].max() > 100 and not m.GetLastErrorText()
    assert mean <= 2.0 and p99 <= 8.0
    m.KeyLightsOff()
    m.SetRenderBackendToGPU()
    unlit = s.render()
    assert gpu[..., :3].mean() > unlit[..., :3].mean() + 3


# ---- the Python core API --------------------------------------------------------------


def ball(n=24):
    z, y, x = np.mgrid[0:n, 0:n, 0:n].astype(np.float32)
    c = (n - 1) / 2
    return np.clip(1.5 - np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2) / (0.3 * n), 0, 1).astype(np.float32)


OPACITY = [(0.0, 0.0), (0.4, 0.0), (0.6, 0.9), (1.0, 0.9)]


def test_core_render_key_lights_and_readings():
    v = ball()
    base = dict(opacity=OPACITY, width=24, height=24, dim1=0.0, dim2=0.0)
    img, st = core.render(v, key_lights=[dict(direction=(0, 0, 1), intensity=0.8)], **base)
    assert st["key_lights"] == 1 and st["shadow_seconds"] > 0.0 and img[..., 0].max() > 0.5
    head, st = core.render(v, key_lights=[dict(headlight=True, intensity=0.8)], **base)
    assert st["shadow_seconds"] == 0.0
    eq14, _ = core.render(v, opacity=OPACITY, width=24, height=24, dim1=0.0, dim2=0.8)
    assert np.array_equal(head, eq14), "a headlight key light is Eq 14"
    for reading in ("headlight", "schlick", "lambert"):
        core.render(v, opacity=OPACITY, width=8, height=8, mode="transmitted", transmitted=reading)
    flat, _ = core.render(v, key_lights=[dict(headlight=True)], **base)
    shaded, _ = core.render(v, key_lights=[dict(headlight=True)], shade=True,
                            material=dict(ambient=0.0, diffuse=1.0, specular=0.0), **base)
    rim = int(np.argmax(flat[12, :, 3] > 0.5))  # the ball's leftmost pixel on the middle row
    assert flat[12, 12, 0] > 0.3 and abs(shaded[12, 12, 0] - flat[12, 12, 0]) < 0.05 * flat[12, 12, 0]
    assert shaded[12, rim, 0] < 0.7 * flat[12, rim, 0], "Lambert falls towards the rim"


@pytest.mark.parametrize("lights, message", [
    ([dict(direction=(0, 0, 0))], "direction must be finite and non-zero"),
    ([dict()], "needs a direction"),
    ([dict(headlight=True, intensity=-1)], "intensity is -1"),
    ([dict(headlight=True, colour=(1, 1, 1))], "unknown key 'colour'"),
    ([dict(headlight=True)] * 7, "at most 6"),
])
def test_core_render_refuses_bad_key_lights(lights, message):
    with pytest.raises(ValueError, match=message):
        core.render(ball(8), opacity=OPACITY, width=4, height=4, key_lights=lights)


def test_key_light_direction_is_in_the_view_frame():
    assert np.allclose(core.key_light_direction(0, 0, (0, 0, 5), (0, 1, 0)), (0, 0, 1))
    assert np.allclose(core.key_light_direction(90, 0, (0, 0, 5), (0, 1, 0)), (1, 0, 0))
    assert np.allclose(core.key_light_direction(0, 90, (0, 0, 5), (0, 1, 0)), (0, 1, 0))
