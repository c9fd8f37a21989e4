# A standalone consumer of the installed Shadowless package: renders a volume file with
# vtkAmbientFieldVolumeMapper and writes a PNG. Build it against an install:
#   cmake --install build --prefix "$PWD/out/prefix"
#   cmake -S Examples/Cxx -B out/example -G Ninja -DCMAKE_PREFIX_PATH="$PWD/out/prefix"
#   cmake --build out/example
#   out/example/RenderCT .cache/data/lung1_image.nrrd out/lung1.png
# Without a DISPLAY it renders through EGL (Shadowless::RenderingHeadless, when built).
cmake_minimum_required(VERSION 3.16)
# C as well: VTK's exported MPI targets need MPI_C.
project(ShadowlessExamples LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()

# Finds VTK 9.2 (the components the modules need) itself.
find_package(Shadowless 0.1 REQUIRED)
# What this program uses besides.
find_package(VTK REQUIRED COMPONENTS
  CommonCore CommonDataModel IOImage ImagingCore RenderingCore RenderingOpenGL2 RenderingVolume)

add_executable(RenderCT RenderCT.cxx)
target_link_libraries(RenderCT PRIVATE
  ${Shadowless_VTK_MODULES}
  VTK::CommonCore VTK::CommonDataModel VTK::IOImage VTK::ImagingCore VTK::RenderingCore
  VTK::RenderingOpenGL2 VTK::RenderingVolume)
# Registers the object-factory overrides: vtkAmbientFieldVolumeMapper::New() returns
# vtkOpenGLAmbientFieldVolumeMapper, vtkRenderWindow::New() the OpenGL window (the headless
# EGL one when there is no DISPLAY and Shadowless::RenderingHeadless is in the package).
vtk_module_autoinit(TARGETS RenderCT MODULES ${Shadowless_VTK_MODULES} VTK::RenderingOpenGL2)
