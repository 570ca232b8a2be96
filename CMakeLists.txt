cmake_minimum_required(VERSION 3.16)
# C is needed: ParaView's CMake configuration runs an HDF5 C test compile.
project(LightDiffusion VERSION 0.1.0 LANGUAGES C CXX)

include(GNUInstallDirs)
include(CTest)

if (NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif ()
set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
option(BUILD_SHARED_LIBS "Build shared libraries" ON)

# The plugin needs ParaView; the VTK module alone needs only VTK (for example ParaView's own,
# VTK_DIR=/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk on Debian 12).
option(LIGHTDIFFUSION_BUILD_PLUGIN "Build the ParaView plugin (needs ParaView)" ON)
if (LIGHTDIFFUSION_BUILD_PLUGIN)
  find_package(ParaView 5.10 REQUIRED)
else ()
  find_package(VTK REQUIRED COMPONENTS CommonCore CommonDataModel CommonExecutionModel
    OPTIONAL_COMPONENTS FiltersCore FiltersGeometry FiltersSources ImagingCore IOImage IOXML
    InteractionStyle RenderingCore RenderingOpenGL2 RenderingVolume RenderingVolumeOpenGL2
    TestingRendering)
endif ()
find_package(OpenCL REQUIRED)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_BINDIR}")
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/${CMAKE_INSTALL_LIBDIR}")

set(lightdiffusion_cmake_destination "${CMAKE_INSTALL_LIBDIR}/cmake/LightDiffusion")

vtk_module_scan(
  MODULE_FILES     "${CMAKE_CURRENT_SOURCE_DIR}/Filters/vtk.module"
  REQUEST_MODULES  LightDiffusion::Filters
  PROVIDES_MODULES lightdiffusion_modules
  ENABLE_TESTS     OFF)

vtk_module_build(
  MODULES             ${lightdiffusion_modules}
  INSTALL_EXPORT      LightDiffusion
  CMAKE_DESTINATION   "${lightdiffusion_cmake_destination}"
  HEADERS_DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/LightDiffusion"
  VERSION             "${PROJECT_VERSION}")

vtk_module_export_find_packages(
  CMAKE_DESTINATION "${lightdiffusion_cmake_destination}"
  FILE_NAME         "LightDiffusion-vtk-module-find-packages.cmake"
  MODULES           ${lightdiffusion_modules})

if (LIGHTDIFFUSION_BUILD_PLUGIN)
  paraview_plugin_scan(
    PLUGIN_FILES      "${CMAKE_CURRENT_SOURCE_DIR}/Plugin/paraview.plugin"
    PROVIDES_PLUGINS  lightdiffusion_plugins
    ENABLE_BY_DEFAULT ON)
  paraview_plugin_build(
    RUNTIME_DESTINATION  "${CMAKE_INSTALL_BINDIR}"
    LIBRARY_DESTINATION  "${CMAKE_INSTALL_LIBDIR}"
    LIBRARY_SUBDIRECTORY "${PARAVIEW_PLUGIN_SUBDIR}"
    PLUGINS              ${lightdiffusion_plugins})
endif ()

# The package a downstream project finds with find_package(LightDiffusion).
include(CMakePackageConfigHelpers)
set(LIGHTDIFFUSION_VTK_DIR "${VTK_DIR}")
configure_package_config_file(
  "${CMAKE_CURRENT_SOURCE_DIR}/CMake/LightDiffusionConfig.cmake.in"
  "${CMAKE_BINARY_DIR}/${lightdiffusion_cmake_destination}/LightDiffusionConfig.cmake"
  INSTALL_DESTINATION "${lightdiffusion_cmake_destination}")
write_basic_package_version_file(
  "${CMAKE_BINARY_DIR}/${lightdiffusion_cmake_destination}/LightDiffusionConfigVersion.cmake"
  VERSION "${PROJECT_VERSION}"
  COMPATIBILITY SameMinorVersion)
install(
  FILES
    "${CMAKE_BINARY_DIR}/${lightdiffusion_cmake_destination}/LightDiffusionConfig.cmake"
    "${CMAKE_BINARY_DIR}/${lightdiffusion_cmake_destination}/LightDiffusionConfigVersion.cmake"
  DESTINATION "${lightdiffusion_cmake_destination}")

add_subdirectory(Examples)
if (BUILD_TESTING)
  add_subdirectory(Testing)
endif ()
