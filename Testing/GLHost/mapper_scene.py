"""The scene of glhost.mapper_agreement, rendered by the VTK mapper.

    python mapper_scene.py OUT.npz

renders each case of CASES with shadowless.vtkAmbientFieldVolumeMapper in an off-screen
VTK window (an X display or the headless EGL window), and saves per case the 8-bit image
(height, width, 4, top row first), the camera's world -> NDC matrix (row-major, the
matrix the mapper unprojects with) and, once, the fusion shader source VTK compiles from
the text the mapper hands it (GetFusionShaderTemplate: the .glsl with the core's constants). test_glhost_mapper.py runs it in a child process (under xvfb-run
when VTK has no window here) and renders the same cases through the GL host.
"""

import sys

import numpy as np

N = 40
SPACING = (1.0, 1.25, 0.8)
ORIGIN = (-7.0, 3.0, 11.0)
OPACITY = [(0.0, 0.0), (0.3, 0.0), (1.0, 0.35)]
COLOR = [(0.0, 0.2, 0.4, 1.0), (0.6, 1.0, 0.8, 0.5), (1.0, 1.0, 1.0, 1.0)]
LIGHTS = 24
FIELD_SCALE = 0.5
SIZE = (120, 96)
# name: (mode, mapper shading mode, interpolation, mapper interpolation, azimuth, elevation)
CASES = {
    "fusion": ("fusion", "FUSION", "masked-trilinear", "MASKED_TRILINEAR", 30.0, 20.0),
    "ambient": ("ambient", "AMBIENT_ONLY", "masked-trilinear", "MASKED_TRILINEAR", 30.0, 20.0),
    "transmitted": ("transmitted", "TRANSMITTED_ONLY", "masked-trilinear", "MASKED_TRILINEAR", 30.0, 20.0),
    "dvr": ("dvr", "PLAIN_DVR", "masked-trilinear", "MASKED_TRILINEAR", 30.0, 20.0),
    "fusion-idw-side": ("fusion", "FUSION", "idw", "INVERSE_DISTANCE", -60.0, 35.0),
}

# The fusion shader as vtkOpenGLQuadHelper passes it to VTK's shader cache.
QUAD_VS = ("//VTK::System::Dec\nin vec4 ndCoordIn;\nin vec2 texCoordIn;\nout vec2 texCoord;\n"
           "void main()\n{\n  gl_Position = ndCoordIn;\n  texCoord = texCoordIn;\n}\n")


def volume():
    """A smooth ball, [z, y, x] float32."""
    z, y, x = np.mgrid[0:N, 0:N, 0:N].astype(np.float64)
    c = 0.5 * (N - 1)
    r = np.sqrt((x - c) ** 2 + (y - c) ** 2 + (z - c) ** 2)
    return (0.5 * (1.0 - np.tanh((r - 0.38 * N) / 1.5))).astype(np.float32)


def render_mapper(out_path):
    import shadowless
    from shadowless import scene
    from vtkmodules.vtkRenderingCore import vtkVolume

    vol_np = volume()
    result = {}
    for name, (_mode, shading, _interp, interp_enum, az, el) in CASES.items():
        window, renderer = scene.offscreen_window(*SIZE)
        m = shadowless.vtkAmbientFieldVolumeMapper()
        m.SetInputData(scene.image_data(vol_np, SPACING, ORIGIN))
        m.SetNumberOfLights(LIGHTS)
        m.SetFieldResolutionScale(FIELD_SCALE)
        m.SetShadingMode(getattr(m, shading))
        m.SetAmbientInterpolation(getattr(m, interp_enum))
        m.SetRenderBackendToGPU()
        vol = vtkVolume()
        vol.SetMapper(m)
        vol.SetProperty(scene.volume_property(OPACITY, COLOR))
        renderer.AddVolume(vol)
        cam = scene.frame_camera(renderer, vol.GetBounds(), az, el, 30.0)
        window.Render()
        if m.GetLastErrorText():
            raise SystemExit(f"mapper_scene: {name}: {m.GetLastErrorText()}")
        rgba = scene.read_rgba(window)
        w2n = cam.GetCompositeProjectionTransformMatrix(SIZE[0] / SIZE[1], -1, 1)
        result[f"{name}_image"] = np.rint(rgba * 255.0).astype(np.uint8)
        result[f"{name}_world_to_ndc"] = np.array(
            [w2n.GetElement(r, c) for r in range(4) for c in range(4)], dtype=np.float64)
        if "fragment" not in result:
            fusion_fs = shadowless.vtkOpenGLAmbientFieldVolumeMapper.GetFusionShaderTemplate()
            prog = window.GetShaderCache().ReadyShaderProgram(QUAD_VS, fusion_fs, "")
            result["fragment"] = np.array(prog.GetFragmentShader().GetSource())
            result["vertex"] = np.array(prog.GetVertexShader().GetSource())
        renderer.RemoveAllViewProps()
        m.ReleaseGraphicsResources(window)
        window.Finalize()
    np.savez(out_path, **result)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        raise SystemExit("usage: mapper_scene.py OUT.npz")
    render_mapper(sys.argv[1])
