# The VTK C++ example application (kept working by a test).
add_executable(LightDiffusionViewer Cxx/LightDiffusionViewer.cxx)
target_link_libraries(LightDiffusionViewer PRIVATE LightDiffusion::Filters VTK::CommonCore
  VTK::CommonDataModel VTK::IOImage VTK::IOXML VTK::InteractionStyle VTK::RenderingCore
  VTK::RenderingOpenGL2 VTK::RenderingVolume VTK::RenderingVolumeOpenGL2)
vtk_module_autoinit(TARGETS LightDiffusionViewer
  MODULES VTK::InteractionStyle VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
