# The OpenCL kernels are embedded as a C string at build time: editing Kernels/*.cl rebuilds
# only this library, and nothing is read from disk at run time. The kernel files are joined,
# in this order (each may use what the ones before it define), into one program source by a
# build-time command, which CMake/ldEmbedKernels.cmake then turns into core/ldKernels.cxx
# (the symbol ldKernels, declared by core/ldKernels.h).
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
# The VTK-free core (Filters/ld*.{h,cxx}, the OpenCL backend and the embedded kernels) is one
# object library: the static library LightDiffusionCore, which standalone programs link with
# only libOpenCL and the C++ runtime (ldGpuCheck), and the VTK module are both built from its
# objects, so the core is compiled once and every symbol of it is in the module.
set(ld_core_classes
  ldAutoContrast
  ldCoarsening
  ldConjugateGradient
  ldHistory
  ldLabels
  ldMedium
  ldMediumBuilder
  ldMultigrid
  ldOpenCLContext
  ldOpenCLSolver
  ldPartition
  ldProblem
  ldReferenceSolver
  ldRegion
  ldSettings
  ldSolution
  ldSolver
  ldSources
  ldStepTuning
  ldTransferFunction)
set(ld_core_private_classes
  ldOpenCLMultigrid
  ldOpenCLResources
  ldOpenCLSteady
  ldOpenCLStepper)
set(ld_core_dir "${CMAKE_CURRENT_BINARY_DIR}/core")
set(ld_embedded_kernels "${ld_core_dir}/ldKernels.cxx")
set(ld_embed_script "${CMAKE_CURRENT_SOURCE_DIR}/../CMake/ldEmbedKernels.cmake")
add_custom_command(
  OUTPUT  "${ld_embedded_kernels}"
  COMMAND "${CMAKE_COMMAND}" "-DINPUT=${ld_joined_kernels}" "-DOUTPUT=${ld_embedded_kernels}"
          -P "${ld_embed_script}"
  DEPENDS "${ld_joined_kernels}" "${ld_embed_script}"
  COMMENT "Embedding the OpenCL kernels into ldKernels.cxx"
  VERBATIM)
# The core's export macro (the module's header of the same name says the same on this
# platform) and the declaration of the embedded source.
file(WRITE "${ld_core_dir}/LightDiffusionFiltersModule.h.in"
  "#ifndef LIGHTDIFFUSIONFILTERS_EXPORT_H\n#define LIGHTDIFFUSIONFILTERS_EXPORT_H\n"
  "#if defined(_WIN32)\n#define LIGHTDIFFUSIONFILTERS_EXPORT\n#else\n"
  "#define LIGHTDIFFUSIONFILTERS_EXPORT __attribute__((visibility(\"default\")))\n#endif\n"
  "#define LIGHTDIFFUSIONFILTERS_NO_EXPORT\n#endif\n")
configure_file("${ld_core_dir}/LightDiffusionFiltersModule.h.in"
  "${ld_core_dir}/LightDiffusionFiltersModule.h" COPYONLY)
file(WRITE "${ld_core_dir}/ldKernels.h.in"
  "#ifndef ldKernels_h\n#define ldKernels_h\nextern const char* ldKernels;\n#endif\n")
configure_file("${ld_core_dir}/ldKernels.h.in" "${ld_core_dir}/ldKernels.h" COPYONLY)

vtk_module_find_package(PRIVATE PACKAGE OpenCL)

set(ld_core_sources "${ld_embedded_kernels}")
foreach (c IN LISTS ld_core_classes ld_core_private_classes)
  list(APPEND ld_core_sources "${c}.cxx")
endforeach ()
add_library(LightDiffusionCoreObjects OBJECT ${ld_core_sources})
set_target_properties(LightDiffusionCoreObjects PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(LightDiffusionCoreObjects PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>" "$<BUILD_INTERFACE:${ld_core_dir}>")
target_compile_definitions(LightDiffusionCoreObjects PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(LightDiffusionCoreObjects PUBLIC OpenCL::OpenCL)
add_library(LightDiffusionCore STATIC $<TARGET_OBJECTS:LightDiffusionCoreObjects>)
target_include_directories(LightDiffusionCore PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>" "$<BUILD_INTERFACE:${ld_core_dir}>")
target_compile_definitions(LightDiffusionCore PUBLIC CL_TARGET_OPENCL_VERSION=120)
target_link_libraries(LightDiffusionCore PUBLIC OpenCL::OpenCL)

set(ld_core_headers)
foreach (c IN LISTS ld_core_classes)
  list(APPEND ld_core_headers "${c}.h")
endforeach ()
set(ld_core_private_headers)
foreach (c IN LISTS ld_core_private_classes)
  list(APPEND ld_core_private_headers "${c}.h")
endforeach ()

vtk_module_add_module(LightDiffusion::Filters
  CLASSES
    vtkLightDiffusion
    vtkLightDiffusionSeedSource
  NOWRAP_CLASSES
    vtkLightDiffusionHalo
    vtkLightDiffusionInputs
    vtkLightDiffusionLabels
    vtkLightDiffusionOutput
    vtkLightDiffusionPieces
    vtkLightDiffusionSolvers
  HEADERS
    ${ld_core_headers}
  SOURCES
    $<TARGET_OBJECTS:LightDiffusionCoreObjects>
  PRIVATE_HEADERS
    ${ld_core_private_headers}
    ldOpenCLKernels.h)

vtk_module_link(LightDiffusion::Filters PRIVATE OpenCL::OpenCL)
vtk_module_definitions(LightDiffusion::Filters PRIVATE CL_TARGET_OPENCL_VERSION=120)
