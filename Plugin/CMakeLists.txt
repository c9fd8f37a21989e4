# ParaView plugin "ShadowlessPlugin": the "Shadowless Volume" representation (docs/plugin.md).
#   Representation/    VTK module Shadowless::ParaViewRepresentation (the representation
#                      class and the mapper subclass it renders with)
#   ShadowlessPlugin/  paraview.plugin, the paraview_add_plugin call, the server-manager XML
#   Testing/           pvpython / pvbatch / GUI / client-server tests
# Output: ${CMAKE_INSTALL_LIBDIR}/paraview-5.11/plugins/ShadowlessPlugin/ShadowlessPlugin.so

vtk_module_scan(
  MODULE_FILES "${CMAKE_CURRENT_SOURCE_DIR}/Representation/vtk.module"
  REQUEST_MODULES Shadowless::ParaViewRepresentation
  PROVIDES_MODULES shadowless_paraview_modules
  ENABLE_TESTS OFF)
vtk_module_build(
  MODULES ${shadowless_paraview_modules}
  PACKAGE ShadowlessParaView
  INSTALL_EXPORT ShadowlessParaView
  CMAKE_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/shadowless
  VERSION ${PROJECT_VERSION}
  SOVERSION 1)

paraview_plugin_scan(
  PLUGIN_FILES "${CMAKE_CURRENT_SOURCE_DIR}/ShadowlessPlugin/paraview.plugin"
  PROVIDES_PLUGINS shadowless_plugins
  ENABLE_BY_DEFAULT ON)
paraview_plugin_build(
  PLUGINS ${shadowless_plugins}
  RUNTIME_DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY_DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY_SUBDIRECTORY "${PARAVIEW_PLUGIN_SUBDIR}"
  PLUGINS_FILE_NAME shadowless.plugins.xml)
set(SHADOWLESS_PLUGIN_FILE
  "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}/${PARAVIEW_PLUGIN_SUBDIR}/ShadowlessPlugin/ShadowlessPlugin.so"
  CACHE INTERNAL "The built ParaView plugin")

if (SHADOWLESS_BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
