# The ParaView plugin: the "Shadowless Volume" representation. The representation class is
# its own VTK module (Representation/), built here like the mapper modules; the plugin
# reuses the modules already built (MODULES without MODULE_FILES, toolchain.md section 3).
paraview_add_plugin(ShadowlessPlugin
  VERSION "${PROJECT_VERSION}"
  MODULES
    Shadowless::RenderingVolume
    Shadowless::RenderingVolumeOpenGL2
    Shadowless::ParaViewRepresentation
  SERVER_MANAGER_XML ShadowlessVolume.xml
  XML_DOCUMENTATION OFF) # ON needs Qt5's CMake packages (toolchain.md section 3)
