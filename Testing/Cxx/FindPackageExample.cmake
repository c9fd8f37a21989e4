# ctest examples.cxx_find_package (cmake -P): the installed package works for another
# project. Installs the main build to a prefix under the build tree, configures and
# builds Examples/Cxx against it (find_package(Shadowless), no VTK_DIR given: the
# package's config finds VTK itself), writes a synthetic .mha and renders it with RenderCT.
# Needs: BUILD_DIR, SOURCE_DIR, WORK_DIR, GENERATOR, PHANTOM_WRITER.
foreach (var IN ITEMS BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR PHANTOM_WRITER)
  if (NOT DEFINED ${var})
    message(FATAL_ERROR "${var} is not set")
  endif ()
endforeach ()

function (run_step name)
  string(TIMESTAMP start "%s")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(TIMESTAMP stop "%s")
  math(EXPR seconds "${stop} - ${start}")
  if (NOT rc EQUAL 0)
    message(FATAL_ERROR "${name} failed (${rc}):\n${out}\n${err}")
  endif ()
  message(STATUS "${name}: ok (${seconds} s)")
  set(step_output "${out}" PARENT_SCOPE)
endfunction ()

set(prefix "${WORK_DIR}/prefix")
set(example_build "${WORK_DIR}/example-build")
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

run_step("install to ${prefix}" "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}")
foreach (f IN ITEMS ShadowlessConfig.cmake ShadowlessConfigVersion.cmake Shadowless-targets.cmake
    Shadowless-vtk-module-properties.cmake)
  if (NOT EXISTS "${prefix}/lib/cmake/shadowless/${f}")
    message(FATAL_ERROR "the install lacks lib/cmake/shadowless/${f}")
  endif ()
endforeach ()

run_step("configure Examples/Cxx" "${CMAKE_COMMAND}" -S "${SOURCE_DIR}/Examples/Cxx" -B "${example_build}"
  -G "${GENERATOR}" -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
run_step("build Examples/Cxx" "${CMAKE_COMMAND}" --build "${example_build}")

set(phantom "${WORK_DIR}/phantom.mha")
set(png "${WORK_DIR}/phantom.png")
run_step("write ${phantom}" "${PHANTOM_WRITER}" "${phantom}" 40)
run_step("RenderCT" "${example_build}/RenderCT" "${phantom}" "${png}" --size 128 --lights 24)
message(STATUS "RenderCT printed:\n${step_output}")
if (NOT step_output MATCHES "mapper: vtkOpenGLAmbientFieldVolumeMapper")
  message(FATAL_ERROR "RenderCT did not get the OpenGL mapper from New()")
endif ()
if (NOT step_output MATCHES "precompute: [0-9.]+ s")
  message(FATAL_ERROR "RenderCT did not print the precompute time")
endif ()
if (NOT EXISTS "${png}")
  message(FATAL_ERROR "RenderCT wrote no ${png}")
endif ()
file(SIZE "${png}" png_size)
if (png_size LESS 100)
  message(FATAL_ERROR "${png} is only ${png_size} bytes")
endif ()
message(STATUS "${png}: ${png_size} bytes")
