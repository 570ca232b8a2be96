# The OpenCL kernels are embedded as a C string at build time: editing Kernels/*.cl rebuilds
# only this library, and nothing is read from disk at run time. The kernel files are joined,
# in this order (each may use what the ones before it define), into one program source by a
# build-time command, which vtk_encode_string then turns into ldKernels.h / ldKernels.cxx
# (the symbol ldKernels).
set(ld_kernel_sources
  ldCommon.cl
  ldBoundary.cl
  ldStep.cl
  ldFused.cl
  ldSteady.cl
  ldMultigrid.cl
  ldReduce.cl
  ldOutput.cl)
list(TRANSFORM ld_kernel_sources PREPEND "${CMAKE_CURRENT_SOURCE_DIR}/../Kernels/")
set(ld_join_script "${CMAKE_CURRENT_SOURCE_DIR}/../CMake/ldJoinKernels.cmake")
set(ld_joined_kernels "${CMAKE_CURRENT_BINARY_DIR}/ldKernels.cl")
add_custom_command(
  OUTPUT  "${ld_joined_kernels}"
  COMMAND "${CMAKE_COMMAND}" "-DOUTPUT=${ld_joined_kernels}" "-DINPUTS=${ld_kernel_sources}"
          -P "${ld_join_script}"
  DEPENDS ${ld_kernel_sources} "${ld_join_script}"
  COMMENT "Joining the OpenCL kernels into ldKernels.cl"
  VERBATIM)
vtk_encode_string(
  INPUT         "${ld_joined_kernels}"
  NAME          ldKernels
  HEADER_OUTPUT kernels_header
  SOURCE_OUTPUT kernels_source)

vtk_module_find_package(PRIVATE PACKAGE OpenCL)

vtk_module_add_module(LightDiffusion::Filters
  CLASSES
    vtkLightDiffusion
  NOWRAP_CLASSES
    ldAutoContrast
    ldCoarsening
    ldConjugateGradient
    ldHistory
    ldLabels
    ldMedium
    ldMediumBuilder
    ldMultigrid
    ldOpenCLContext
    ldOpenCLMultigrid
    ldOpenCLSolver
    ldPartition
    ldProblem
    ldReferenceSolver
    ldRegion
    ldSettings
    ldSolution
    ldSolver
    ldSources
    ldTransferFunction
    vtkLightDiffusionHalo
    vtkLightDiffusionInputs
    vtkLightDiffusionLabels
    vtkLightDiffusionOutput
    vtkLightDiffusionPieces
    vtkLightDiffusionSolvers
  PRIVATE_CLASSES
    ldOpenCLResources
    ldOpenCLSteady
    ldOpenCLStepper
  SOURCES
    "${kernels_source}"
  PRIVATE_HEADERS
    ldOpenCLKernels.h
    "${kernels_header}")

vtk_module_link(LightDiffusion::Filters PRIVATE OpenCL::OpenCL)
vtk_module_definitions(LightDiffusion::Filters PRIVATE CL_TARGET_OPENCL_VERSION=120)
