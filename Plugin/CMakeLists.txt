paraview_add_plugin(LightDiffusion
  REQUIRED_ON_SERVER
  VERSION "${PROJECT_VERSION}"
  MODULES LightDiffusion::Filters
  SERVER_MANAGER_XML LightDiffusion.xml)
