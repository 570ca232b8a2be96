# Configures and builds the project without ParaView (LIGHTDIFFUSION_BUILD_PLUGIN=OFF),
# against VTK alone, and runs the C++ filter test of that build: the module must not need
# ParaView.  cmake -DSOURCE_DIR=... -DWORK_DIR=... -DVTK_DIR=... -P RunPlainVTKBuild.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
include("${CMAKE_CURRENT_LIST_DIR}/../CMake/ldRunSteps.cmake")
run("${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${WORK_DIR}" -DLIGHTDIFFUSION_BUILD_PLUGIN=OFF
  "-DVTK_DIR=${VTK_DIR}")
run("${CMAKE_COMMAND}" --build "${WORK_DIR}" --parallel 2)
run("${WORK_DIR}/bin/LightDiffusionCxxTests" TestLightDiffusionFilter)
