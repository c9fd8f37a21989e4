# pytest suites of the Python package (shadowless.core, shadowless.io, the CLI),
# one ctest entry per test file: python.<file>.
#
# The interpreter: the project's venv when it exists at configure time (it has pytest
# and the OpenEXR wheel; scripts/setup.sh makes it from /usr/bin/python3), else the
# Python3 the package was built for. Never the pyenv python3 on PATH (no vtkmodules).
if (EXISTS "${CMAKE_SOURCE_DIR}/.venv/bin/python")
  set(SHADOWLESS_PYTEST_PYTHON "${CMAKE_SOURCE_DIR}/.venv/bin/python")
else ()
  set(SHADOWLESS_PYTEST_PYTHON "${Python3_EXECUTABLE}")
endif ()
message(STATUS "Shadowless Python tests run with ${SHADOWLESS_PYTEST_PYTHON}")
execute_process(
  COMMAND "${SHADOWLESS_PYTEST_PYTHON}" -c "import pytest, numpy, vtkmodules"
  RESULT_VARIABLE _shadowless_pytest_ok OUTPUT_QUIET ERROR_QUIET)
if (NOT _shadowless_pytest_ok EQUAL 0)
  message(WARNING "${SHADOWLESS_PYTEST_PYTHON} cannot import pytest, numpy and vtkmodules: "
    "the python.* tests will fail. Run scripts/setup.sh (it makes .venv with pytest) and "
    "configure again.")
endif ()

file(GLOB _shadowless_pytests CONFIGURE_DEPENDS
  RELATIVE "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_SOURCE_DIR}/test_*.py")
foreach (_file IN LISTS _shadowless_pytests)
  get_filename_component(_name "${_file}" NAME_WE)
  add_test(NAME "python.${_name}"
    COMMAND "${SHADOWLESS_PYTEST_PYTHON}" -m pytest -q -p no:cacheprovider
      "${CMAKE_CURRENT_SOURCE_DIR}/${_file}"
    WORKING_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
  set_tests_properties("python.${_name}" PROPERTIES
    ENVIRONMENT "PYTHONPATH=${SHADOWLESS_PYTHON_SITE};PYTHONDONTWRITEBYTECODE=1;${SHADOWLESS_SANITIZER_PYTHON_ENVIRONMENT}"
    LABELS "python"
    TIMEOUT 300)
endforeach ()
