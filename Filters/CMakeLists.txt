# The OpenCL kernels are embedded as a C string at build time: editing Kernels/*.cl rebuilds
# only this library, and nothing is read from disk at run time.
vtk_encode_string(
  INPUT         "${CMAKE_CURRENT_SOURCE_DIR}/../Kernels/ldKernels.cl"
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
    ldMedium
    ldOpenCLContext
    ldOpenCLSolver
    ldPartition
    ldProblem
    ldReferenceSolver
    ldRegion
    ldSolver
    ldTransferFunction
    vtkLightDiffusionHalo
  SOURCES
    vtkLightDiffusionRegions.cxx
    "${kernels_source}"
  PRIVATE_HEADERS
    "${kernels_header}")

vtk_module_link(LightDiffusion::Filters PRIVATE OpenCL::OpenCL)
vtk_module_definitions(LightDiffusion::Filters PRIVATE CL_TARGET_OPENCL_VERSION=120)
