cmake_minimum_required(VERSION 3.16)
# C is required: VTK's exported MPI targets need MPI_C (toolchain.md, failures table).
project(Shadowless VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")

option(SHADOWLESS_BUILD_TESTING "Build the tests" ON)
option(SHADOWLESS_BUILD_PYTHON "Build the Python package (pybind11 core module, CLI)" ON)
option(SHADOWLESS_BUILD_PLUGIN "Build the ParaView plugin (needs the mapper modules)" OFF)

find_package(glm REQUIRED CONFIG)
find_package(Threads REQUIRED)

if (SHADOWLESS_BUILD_TESTING)
  enable_testing()
endif ()

# VTK-free core: the algorithm (Rendering/Core/README.md).
add_subdirectory(Rendering/Core)

if (SHADOWLESS_BUILD_PYTHON)
  add_subdirectory(Wrapping/Python)
endif ()

if (SHADOWLESS_BUILD_TESTING)
  add_subdirectory(Testing/Core)
  if (SHADOWLESS_BUILD_PYTHON)
    add_subdirectory(Testing/Python)
  endif ()
endif ()

add_subdirectory(bench)
