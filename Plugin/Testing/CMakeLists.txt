# Tests of the ParaView plugin (docs/plugin.md), ctest names paraview.*, label "paraview".
# pvpython / pvbatch / paraview / pvserver of ParaView 5.11 are X-only: every test that
# renders runs through run_with_display.sh (Xvfb when DISPLAY is unset).
find_program(SHADOWLESS_PVPYTHON pvpython REQUIRED)
find_program(SHADOWLESS_PVBATCH pvbatch REQUIRED)
find_program(SHADOWLESS_PVSERVER pvserver REQUIRED)
find_program(SHADOWLESS_PARAVIEW paraview)
find_program(SHADOWLESS_MPIEXEC NAMES mpiexec mpirun)

set(_dir "${CMAKE_CURRENT_SOURCE_DIR}/Python")
set(_display "${CMAKE_CURRENT_SOURCE_DIR}/run_with_display.sh")
set(_temp "${CMAKE_CURRENT_BINARY_DIR}/Temporary")
set(_ct "${CMAKE_SOURCE_DIR}/.cache/data/lung1_image.nrrd")
set(_ct_vti "${_temp}/lung1_sub4.vti")
set(_env
  "SHADOWLESS_PLUGIN=${SHADOWLESS_PLUGIN_FILE}"
  "SHADOWLESS_CT=${_ct}"
  "SHADOWLESS_CT_VTI=${_ct_vti}"
  "SHADOWLESS_BASELINES=${CMAKE_CURRENT_SOURCE_DIR}/Data/Baseline"
  "SHADOWLESS_TESTING_PYTHON=${_dir}"
  "PYTHONPATH=${SHADOWLESS_PYTHON_SITE}"
  "PYTHONDONTWRITEBYTECODE=1")
# A crash is a failure even where the exit status would not show it.
set(_crash "Signal: SIG;Segmentation fault;Traceback")

function (shadowless_paraview_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "PASS" "COMMAND;FIXTURES;SETUP")
  # Each test writes its images into its own folder, so ctest -j cannot mix them up.
  set(test_temp "${_temp}/${name}")
  file(MAKE_DIRECTORY "${test_temp}")
  add_test(NAME "paraview.${name}" COMMAND ${arg_COMMAND} WORKING_DIRECTORY "${test_temp}")
  set_tests_properties("paraview.${name}" PROPERTIES
    ENVIRONMENT "${_env};SHADOWLESS_TEMP=${test_temp}"
    LABELS "paraview"
    TIMEOUT 300
    FAIL_REGULAR_EXPRESSION "${_crash}")
  if (arg_PASS)
    set_tests_properties("paraview.${name}" PROPERTIES PASS_REGULAR_EXPRESSION "${arg_PASS}")
  endif ()
  if (arg_FIXTURES)
    set_tests_properties("paraview.${name}" PROPERTIES FIXTURES_REQUIRED "${arg_FIXTURES}")
  endif ()
  if (arg_SETUP)
    set_tests_properties("paraview.${name}" PROPERTIES FIXTURES_SETUP "${arg_SETUP}")
  endif ()
endfunction ()

file(MAKE_DIRECTORY "${_temp}")

# The XML against the core's limits and the mapper's clamps (no display needed).
shadowless_paraview_test(xml_limits
  COMMAND "${Python3_EXECUTABLE}" "${_dir}/test_plugin_xml.py"
    "${CMAKE_SOURCE_DIR}/Plugin/ShadowlessPlugin/ShadowlessVolume.xml"
    "${CMAKE_SOURCE_DIR}/Plugin/Representation/vtkAmbientFieldVolumeRepresentation.h")

# Rendering, properties, bad input; in both Python front ends, same baselines.
shadowless_paraview_test(pvpython.render
  COMMAND "${_display}" "${SHADOWLESS_PVPYTHON}" "${_dir}/TestShadowlessVolume.py"
  PASS "TestShadowlessVolume: ok")
shadowless_paraview_test(pvbatch.render
  COMMAND "${_display}" "${SHADOWLESS_PVBATCH}" "${_dir}/TestShadowlessVolume.py"
  PASS "TestShadowlessVolume: ok")
# Negative test: against a wrong baseline (the right one flipped) the comparison must fail.
shadowless_paraview_test(pvbatch.wrong_baseline
  COMMAND "${_display}" "${SHADOWLESS_PVBATCH}" "${_dir}/TestShadowlessVolume.py" --wrong-baseline
  PASS "FAILED: ShadowlessVolume: vtkTesting FAILED")
set_tests_properties(paraview.pvbatch.wrong_baseline PROPERTIES
  FAIL_REGULAR_EXPRESSION "${_crash};comparison cannot fail;no baseline")

# What recomputes the field, and progress reaching ParaView's progress handler.
shadowless_paraview_test(pvpython.precompute_count
  COMMAND "${_display}" "${SHADOWLESS_PVPYTHON}" "${_dir}/TestShadowlessPrecomputeCount.py"
  PASS "TestShadowlessPrecomputeCount: ok")

# The view's lights reach the mapper (key lights), the Shade checkbox too.
shadowless_paraview_test(pvpython.key_lights
  COMMAND "${_display}" "${SHADOWLESS_PVPYTHON}" "${_dir}/TestShadowlessKeyLights.py"
  PASS "TestShadowlessKeyLights: ok")

# The example state script.
shadowless_paraview_test(pvbatch.state_example
  COMMAND "${_display}" "${SHADOWLESS_PVBATCH}" "${_dir}/TestShadowlessStateExample.py"
    "${CMAKE_SOURCE_DIR}/Examples/ParaView/shadowless_ct_bone_state.py"
  PASS "TestShadowlessStateExample: ok")

# Client-server: pvserver on localhost, pvpython client (one X server for both).
shadowless_paraview_test(client_server
  COMMAND "${_display}" "${SHADOWLESS_PVPYTHON}" "${_dir}/TestShadowlessClientServer.py"
    "${SHADOWLESS_PVSERVER}"
  PASS "TestShadowlessClientServer: ok")
# After the test passes, pvpython's teardown reports the closed socket of the exited
# server ("Broken pipe"); that is not a failure.

# pvpython without any X server: the render test, unchanged, through the headless EGL
# window (run_headless.py), against the same baselines as under Xvfb.
shadowless_paraview_test(pvpython.render_egl
  COMMAND "${CMAKE_COMMAND}" -E env --unset=DISPLAY
    "${SHADOWLESS_PVPYTHON}" "${_dir}/run_headless.py" "${_dir}/TestShadowlessVolume.py"
  PASS "run_headless: vtkRenderWindow.. is vtkHeadlessEGLRenderWindow.*TestShadowlessVolume: ok")

# The GUI: paraview runs the startup script, then its own event loop brings the
# asynchronous fields; the script ends the process itself (os._exit) once it has checked.
if (SHADOWLESS_PARAVIEW)
  shadowless_paraview_test(gui.async_precompute
    COMMAND "${_display}" "${SHADOWLESS_PARAVIEW}" "--script=${_dir}/TestShadowlessGUI.py"
    PASS "TestShadowlessGUI: ok")
else ()
  message(WARNING "paraview (the GUI) not found: the test paraview.gui.async_precompute is not registered")
endif ()

# mpiexec -n 2 pvbatch: must not crash; prints its difference from the single-process
# image. Reads the CT as .vti pieces (fixture), since the gzip NRRD cannot be read in pieces.
shadowless_paraview_test(ct_pieces
  COMMAND "${Python3_EXECUTABLE}" "${_dir}/make_ct_piece_data.py" "${_ct}" "${_ct_vti}"
  SETUP shadowless_ct_pieces)
if (SHADOWLESS_MPIEXEC)
  set(_mpi_root)
  execute_process(COMMAND id -u OUTPUT_VARIABLE _uid OUTPUT_STRIP_TRAILING_WHITESPACE)
  if (_uid STREQUAL "0")
    set(_mpi_root --allow-run-as-root) # Open MPI refuses root without it
  endif ()
  # The field and image of the CT split across ranks (docs/distributed.md): one process
  # first (its field checked the same way; its images are the others' reference), then
  # 2 and 3 ranks (an odd split). --symmetric: every rank runs the script and checks its
  # own field. --oversubscribe: more ranks than cores (this machine has 2).
  set(_mpi_ref "${_temp}/mpi_reference")
  shadowless_paraview_test(mpi1.pvbatch
    COMMAND "${_display}" "${SHADOWLESS_PVBATCH}" "${_dir}/TestShadowlessMPI.py" "${_mpi_ref}"
    PASS "TestShadowlessMPI: ok"
    FIXTURES shadowless_ct_pieces
    SETUP shadowless_mpi_reference)
  foreach (_n 2 3)
    shadowless_paraview_test(mpi${_n}.pvbatch
      COMMAND "${_display}" "${SHADOWLESS_MPIEXEC}" ${_mpi_root} --oversubscribe -n ${_n}
        "${SHADOWLESS_PVBATCH}" --symmetric "${_dir}/TestShadowlessMPI.py" "${_mpi_ref}"
      PASS "rank 0/${_n}.[ 0-9.]+ s: TestShadowlessMPI: ok"
      FIXTURES shadowless_ct_pieces shadowless_mpi_reference)
  endforeach ()
  # A pvpython client with a 2-rank pvserver: the image against the one-process ones,
  # per-rank precompute counts from the server's log.
  shadowless_paraview_test(mpi2.client_server
    COMMAND "${_display}" "${SHADOWLESS_PVPYTHON}" "${_dir}/TestShadowlessClientServerMPI.py" "${_mpi_ref}"
      "${SHADOWLESS_MPIEXEC}" 2 ${_mpi_root} --oversubscribe -- "${SHADOWLESS_PVSERVER}"
    PASS "TestShadowlessClientServerMPI: ok"
    FIXTURES shadowless_ct_pieces shadowless_mpi_reference)
  foreach (_t mpi1.pvbatch mpi2.pvbatch mpi3.pvbatch mpi2.client_server)
    set_tests_properties(paraview.${_t} PROPERTIES FAIL_REGULAR_EXPRESSION "${_crash};FAILED")
  endforeach ()
else ()
  message(WARNING "mpiexec not found: the tests paraview.mpi*.pvbatch are not registered")
endif ()
