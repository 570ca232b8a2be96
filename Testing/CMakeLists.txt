# C++ tests: one test function per file, named after its file, in one driver.
set(lightdiffusion_cxx_tests
  TestLightDiffusionBackends.cxx
  TestLightDiffusionBadInput.cxx
  TestLightDiffusionCore.cxx
  TestLightDiffusionDevices.cxx
  TestLightDiffusionDirection.cxx
  TestLightDiffusionFilter.cxx
  TestLightDiffusionHalf.cxx
  TestLightDiffusionMultigrid.cxx
  TestLightDiffusionOpticalModel.cxx
  TestLightDiffusionPartition.cxx
  TestLightDiffusionProperties.cxx
  TestLightDiffusionRandomized.cxx
  TestLightDiffusionRegionAdvice.cxx
  TestLightDiffusionRegionGrowth.cxx
  TestLightDiffusionRegionRelay.cxx
  TestLightDiffusionRegions.cxx
  TestLightDiffusionResolution.cxx
  TestLightDiffusionResume.cxx
  TestLightDiffusionScales.cxx
  TestLightDiffusionTime.cxx
  TestLightDiffusionTuning.cxx
  TestLightDiffusionWriteRead.cxx)
create_test_sourcelist(lightdiffusion_test_sources LightDiffusionCxxTests.cxx
  ${lightdiffusion_cxx_tests})
list(TRANSFORM lightdiffusion_cxx_tests PREPEND "Cxx/")
add_executable(LightDiffusionCxxTests LightDiffusionCxxTests.cxx ${lightdiffusion_cxx_tests})
# The tests reach into the VTK-free core, whose headers live with the module's sources.
target_include_directories(LightDiffusionCxxTests PRIVATE
  "${CMAKE_CURRENT_SOURCE_DIR}/Cxx" "${PROJECT_SOURCE_DIR}/Filters")
target_link_libraries(LightDiffusionCxxTests PRIVATE
  LightDiffusion::Filters VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::IOXML)
target_compile_definitions(LightDiffusionCxxTests PRIVATE
  "LD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"" "LD_BINARY_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\"")

foreach (test_file IN LISTS lightdiffusion_cxx_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  add_test(NAME "Cxx.${test_name}" COMMAND LightDiffusionCxxTests "${test_name}")
  set_tests_properties("Cxx.${test_name}" PROPERTIES SKIP_RETURN_CODE 125 LABELS "cxx")
endforeach ()
set_property(TEST Cxx.TestLightDiffusionRegions APPEND PROPERTY LABELS regions)
set_property(TEST Cxx.TestLightDiffusionRegionGrowth APPEND PROPERTY LABELS regions)
set_property(TEST Cxx.TestLightDiffusionRegionAdvice APPEND PROPERTY LABELS regions)
set_property(TEST Cxx.TestLightDiffusionRegionRelay APPEND PROPERTY LABELS regions)
set_property(TEST Cxx.TestLightDiffusionBackends APPEND PROPERTY LABELS opencl)
set_property(TEST Cxx.TestLightDiffusionTuning APPEND PROPERTY LABELS opencl)
set_property(TEST Cxx.TestLightDiffusionMultigrid APPEND PROPERTY LABELS opencl)

# The plugin in pvpython, through paraview.simple.
if (LIGHTDIFFUSION_BUILD_PLUGIN)
  find_program(LIGHTDIFFUSION_PVPYTHON pvpython HINTS "${ParaView_PREFIX_PATH}/bin" REQUIRED)
  add_test(NAME Python.TestLightDiffusionPlugin
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionPlugin.py"
            "$<TARGET_FILE:LightDiffusion>")
  set_tests_properties(Python.TestLightDiffusionPlugin PROPERTIES LABELS "python;plugin")
  # The first Apply with every property left alone (seed, solver, contrast, what Apply shows).
  add_test(NAME Python.TestLightDiffusionDefaults
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionDefaults.py"
            "$<TARGET_FILE:LightDiffusion>")
  set_tests_properties(Python.TestLightDiffusionDefaults PROPERTIES LABELS "python;plugin")
  # The same first Apply in the ParaView GUI itself (its Apply behaviour, not an emulation):
  # a recorded event playback, then a check from the GUI's Python shell that ends the GUI.
  find_program(LIGHTDIFFUSION_PARAVIEW paraview HINTS "${ParaView_PREFIX_PATH}/bin")
  if (LIGHTDIFFUSION_PARAVIEW)
    add_test(NAME GUI.FirstApply
      COMMAND "${CMAKE_COMMAND}" -E env "PV_PLUGIN_PATH=$<TARGET_FILE_DIR:LightDiffusion>"
              "${LIGHTDIFFUSION_PARAVIEW}" --dr "--data-directory=${PROJECT_SOURCE_DIR}"
              "--test-script=${CMAKE_CURRENT_SOURCE_DIR}/GUI/TestLightDiffusionFirstApply.xml")
    set_tests_properties(GUI.FirstApply PROPERTIES LABELS "gui;plugin" TIMEOUT 180)
  endif ()
  # Regions on phantoms with ground truth (Testing/Regions), DominantSeed, automatic contrast.
  add_test(NAME Python.TestLightDiffusionRegions
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionRegions.py"
            "$<TARGET_FILE:LightDiffusion>" "${CMAKE_CURRENT_BINARY_DIR}/regions-test")
  set_tests_properties(Python.TestLightDiffusionRegions PROPERTIES LABELS "python;plugin;regions" TIMEOUT 600)
endif ()

# Distributed runs (pvbatch under mpirun) equal the serial result: the serial run writes the
# reference, then 2, 3 and 4 ranks each compare their pieces with it.
if (LIGHTDIFFUSION_BUILD_PLUGIN)
  find_program(LIGHTDIFFUSION_PVBATCH pvbatch HINTS "${ParaView_PREFIX_PATH}/bin")
  find_program(LIGHTDIFFUSION_MPIEXEC NAMES mpiexec mpirun)
  if (LIGHTDIFFUSION_PVBATCH AND LIGHTDIFFUSION_MPIEXEC)
    set(mpi_script "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionMPI.py")
    set(mpi_refs "${CMAKE_CURRENT_BINARY_DIR}/mpi-reference")
    add_test(NAME MPI.Serial
      COMMAND "${LIGHTDIFFUSION_PVBATCH}" --symmetric "${mpi_script}" "$<TARGET_FILE:LightDiffusion>"
              "${mpi_refs}" --write)
    set_tests_properties(MPI.Serial PROPERTIES FIXTURES_SETUP MPIReference LABELS "mpi")
    # Open MPI refuses to run as root, and more ranks than cores, unless told.
    set(mpi_flags --allow-run-as-root --oversubscribe)
    foreach (ranks 2 3 4)
      add_test(NAME MPI.Ranks${ranks}
        COMMAND "${LIGHTDIFFUSION_MPIEXEC}" ${mpi_flags} -np ${ranks}
                "${LIGHTDIFFUSION_PVBATCH}" --symmetric "${mpi_script}" "$<TARGET_FILE:LightDiffusion>"
                "${mpi_refs}")
      set_tests_properties(MPI.Ranks${ranks} PROPERTIES
        FIXTURES_REQUIRED MPIReference LABELS "mpi" TIMEOUT 300 RUN_SERIAL TRUE)
    endforeach ()
    # The README's pvbatch example: the main job on 2 ranks, written as a .pvti.
    add_test(NAME Examples.DistributedJob
      COMMAND "${LIGHTDIFFUSION_MPIEXEC}" ${mpi_flags} -np 2 "${LIGHTDIFFUSION_PVBATCH}"
              "${PROJECT_SOURCE_DIR}/Examples/distributed_job.py" --plugin "$<TARGET_FILE:LightDiffusion>"
              --output "${CMAKE_CURRENT_BINARY_DIR}/distributed/fluence.pvti")
    set_tests_properties(Examples.DistributedJob PROPERTIES LABELS "example;mpi" TIMEOUT 300
      RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "on 2 rank\\(s\\): [0-9]+ CG iterations.*wrote .*fluence.pvti")
  else ()
    message(WARNING "pvbatch or mpiexec not found: the MPI tests are not registered.")
  endif ()
endif ()

# find_package(LightDiffusion) from an installed tree, in a downstream project.
add_test(NAME Downstream.FindPackage
  COMMAND "${CMAKE_COMMAND}"
    "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
    "-DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/Downstream"
    "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/downstream"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/Downstream/RunDownstreamTest.cmake")
set_tests_properties(Downstream.FindPackage PROPERTIES LABELS "install" TIMEOUT 600)

# The README's C++ example (its CMakeLists.txt and app.cxx, taken from README.md between the
# readme-snippet markers) builds against the installed tree as written and runs on the bundled
# phantom, so that the README's snippet cannot drift from the library.
add_test(NAME Downstream.ReadmeExample
  COMMAND "${CMAKE_COMMAND}"
    "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
    "-DREADME=${PROJECT_SOURCE_DIR}/README.md"
    "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/readme-example"
    -DEXECUTABLE=app
    "-DRUN_ARGS=${PROJECT_SOURCE_DIR}/Data/airway-phantom.vti,25.2,25.2,90.0,${CMAKE_CURRENT_BINARY_DIR}/readme-example/fluence.vti"
    -P "${CMAKE_CURRENT_SOURCE_DIR}/Downstream/RunDownstreamTest.cmake")
set_tests_properties(Downstream.ReadmeExample PROPERTIES LABELS "install;example" TIMEOUT 600)

# The VTK module builds and works without ParaView.
if (LIGHTDIFFUSION_BUILD_PLUGIN)
  add_test(NAME Build.PlainVTK
    COMMAND "${CMAKE_COMMAND}"
      "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}"
      "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/plain-vtk"
      "-DVTK_DIR=${VTK_DIR}"
      -P "${CMAKE_CURRENT_SOURCE_DIR}/PlainVTK/RunPlainVTKBuild.cmake")
  set_tests_properties(Build.PlainVTK PROPERTIES LABELS "install" TIMEOUT 900)

  # The README's main job keeps working (it renders, so it runs under the test command's X server).
  add_test(NAME Examples.MainJob
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${PROJECT_SOURCE_DIR}/Examples/main_job.py"
      --plugin "$<TARGET_FILE:LightDiffusion>"
      --output "${CMAKE_CURRENT_BINARY_DIR}/main-job.png")
  set_tests_properties(Examples.MainJob PROPERTIES LABELS "rendering;example")

  # The README's pvpython example, taken from README.md between its readme-snippet markers,
  # runs as written (in a folder where build/ and Data/ are the project's).
  add_test(NAME Examples.ReadmePython
    COMMAND "${CMAKE_COMMAND}"
      "-DREADME=${PROJECT_SOURCE_DIR}/README.md"
      "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
      "-DDATA_DIR=${PROJECT_SOURCE_DIR}/Data"
      "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/readme-python"
      "-DPVPYTHON=${LIGHTDIFFUSION_PVPYTHON}"
      -P "${CMAKE_CURRENT_SOURCE_DIR}/Downstream/RunReadmePython.cmake")
  set_tests_properties(Examples.ReadmePython PROPERTIES LABELS "example;python;plugin")
endif ()

# Benchmarks are programs, not tests: they print tables and write CSV.
add_executable(ldBenchmark Benchmarks/ldBenchmark.cxx)
target_include_directories(ldBenchmark PRIVATE "${PROJECT_SOURCE_DIR}/Filters")
target_link_libraries(ldBenchmark PRIVATE LightDiffusion::Filters OpenCL::OpenCL)
target_compile_definitions(ldBenchmark PRIVATE LD_BENCHMARK_LINK_OPENCL)

# The standalone check of a device (scripts/gpu-check.sh): linked only with the VTK-free core,
# libOpenCL and (statically) the C++ runtime, so that it runs where nothing is installed.
# Run here on PoCL, every kernel, so that it cannot rot.
add_executable(ldGpuCheck Verification/ldGpuCheck.cxx)
target_include_directories(ldGpuCheck PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/Benchmarks"
  "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")
target_link_libraries(ldGpuCheck PRIVATE LightDiffusionCore -static-libstdc++ -static-libgcc)
target_compile_definitions(ldGpuCheck PRIVATE LD_BENCHMARK_LINK_OPENCL)
add_test(NAME GpuCheck.PoCL
  COMMAND ldGpuCheck --device pthread --kernels all --iterations 120 --sizes 32
          --out "${CMAKE_CURRENT_BINARY_DIR}")
set_tests_properties(GpuCheck.PoCL PROPERTIES LABELS "opencl;verification" TIMEOUT 600
  SKIP_REGULAR_EXPRESSION "no OpenCL device")

# Numerical verification: one ctest per case; the same program writes Testing/VERIFICATION.md.
add_executable(ldVerify Verification/ldVerify.cxx)
target_include_directories(ldVerify PRIVATE "${PROJECT_SOURCE_DIR}/Filters"
  "${CMAKE_CURRENT_SOURCE_DIR}/Cxx")
target_link_libraries(ldVerify PRIVATE LightDiffusion::Filters)
foreach (verification_case IN ITEMS eigenmode eigenmode-continuum point-source point-source-cg
    steady-agreement impulse
    conservation absorption-balance outflow interface wall anisotropic at-limit extreme-media
    shapes strengths determinism)
  add_test(NAME "Verification.${verification_case}"
    COMMAND ldVerify --case "${verification_case}")
  set_tests_properties("Verification.${verification_case}" PROPERTIES
    LABELS "verification" TIMEOUT 1200)
endforeach ()

# The display the rendering tests share must keep every connection (scripts/xvfb.sh starts
# Xvfb with -noreset): without it they aborted at random with "bad X server connection".
find_package(Python3 COMPONENTS Interpreter QUIET)
if (Python3_Interpreter_FOUND)
  add_test(NAME Harness.XServerConnections
    COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestXServerConnections.py")
  set_tests_properties(Harness.XServerConnections PROPERTIES LABELS "rendering;reliability"
    TIMEOUT 120)
endif ()

# Regression-image tests (label rendering): VTK rendering of the filter's output, compared
# with committed baselines in Testing/Data/Baseline. They need a display: the test command
# runs ctest under scripts/xvfb.sh.
set(lightdiffusion_rendering_tests
  TestLightDiffusionIsosurface.cxx
  TestLightDiffusionSliceGlyphs.cxx
  TestLightDiffusionVolume.cxx)
create_test_sourcelist(lightdiffusion_rendering_sources LightDiffusionRenderingTests.cxx
  ${lightdiffusion_rendering_tests})
list(TRANSFORM lightdiffusion_rendering_tests PREPEND "Rendering/")
add_executable(LightDiffusionRenderingTests LightDiffusionRenderingTests.cxx
  ${lightdiffusion_rendering_tests})
target_include_directories(LightDiffusionRenderingTests PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/Rendering"
  "${PROJECT_SOURCE_DIR}/Examples/Cxx")
target_compile_definitions(LightDiffusionRenderingTests PRIVATE
  "LD_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"" "LD_BINARY_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\"")
target_link_libraries(LightDiffusionRenderingTests PRIVATE LightDiffusion::Filters
  VTK::CommonCore VTK::CommonDataModel VTK::CommonExecutionModel VTK::FiltersCore
  VTK::FiltersGeometry VTK::FiltersSources VTK::ImagingCore VTK::IOImage VTK::IOXML
  VTK::InteractionStyle VTK::RenderingCore VTK::RenderingOpenGL2 VTK::RenderingVolume
  VTK::RenderingVolumeOpenGL2 VTK::TestingRendering)
vtk_module_autoinit(TARGETS LightDiffusionRenderingTests
  MODULES VTK::InteractionStyle VTK::RenderingOpenGL2 VTK::RenderingVolumeOpenGL2)
foreach (test_file IN LISTS lightdiffusion_rendering_tests)
  get_filename_component(test_name "${test_file}" NAME_WE)
  add_test(NAME "Rendering.${test_name}" COMMAND LightDiffusionRenderingTests "${test_name}")
  set_tests_properties("Rendering.${test_name}" PROPERTIES LABELS "rendering" TIMEOUT 600)
endforeach ()

if (LIGHTDIFFUSION_BUILD_PLUGIN)
  add_test(NAME Rendering.ParaViewPipelines
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionParaViewRendering.py"
      "$<TARGET_FILE:LightDiffusion>" "${CMAKE_CURRENT_SOURCE_DIR}/Data/Baseline"
      "${CMAKE_CURRENT_BINARY_DIR}/paraview-rendering")
  set_tests_properties(Rendering.ParaViewPipelines PROPERTIES LABELS "rendering;python;plugin" TIMEOUT 600)
endif ()

# Without any OpenCL platform: an empty ICD vendor folder hides every driver.
file(MAKE_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}/no-opencl-vendors")
add_test(NAME Cxx.TestLightDiffusionDevices.NoPlatform
  COMMAND LightDiffusionCxxTests TestLightDiffusionDevices)
set_tests_properties(Cxx.TestLightDiffusionDevices.NoPlatform PROPERTIES LABELS "cxx;reliability"
  ENVIRONMENT "OCL_ICD_VENDORS=${CMAKE_CURRENT_BINARY_DIR}/no-opencl-vendors")
add_test(NAME Cxx.TestLightDiffusionFilter.NoPlatform
  COMMAND LightDiffusionCxxTests TestLightDiffusionFilter)
set_tests_properties(Cxx.TestLightDiffusionFilter.NoPlatform PROPERTIES LABELS "cxx;reliability"
  ENVIRONMENT "OCL_ICD_VENDORS=${CMAKE_CURRENT_BINARY_DIR}/no-opencl-vendors")

# The C++ example application runs on the real CT and writes its picture.
add_test(NAME Examples.CxxViewer
  COMMAND LightDiffusionViewer "${PROJECT_SOURCE_DIR}/Data/lung-airway.vti" -9.9 -174.9 -65.0
    "${CMAKE_CURRENT_BINARY_DIR}/viewer.png" CT)
set_tests_properties(Examples.CxxViewer PROPERTIES LABELS "rendering;example"
  PASS_REGULAR_EXPRESSION "wrote .*viewer.png")

if (LIGHTDIFFUSION_BUILD_PLUGIN)
  add_test(NAME Examples.StateFile
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/Python/TestLightDiffusionState.py"
      "$<TARGET_FILE:LightDiffusion>" "${PROJECT_SOURCE_DIR}/Examples/light-diffusion.pvsm"
      "${PROJECT_SOURCE_DIR}")
  set_tests_properties(Examples.StateFile PROPERTIES LABELS "example;plugin")
endif ()
add_executable(ldSteadyBenchmark Benchmarks/ldSteadyBenchmark.cxx)
# The benchmarks apply the example's CT recipe (Examples/Cxx/LightDiffusionCTRecipe.h, whose
# volume helper needs RenderingCore's headers).
target_include_directories(ldSteadyBenchmark PRIVATE "${PROJECT_SOURCE_DIR}/Filters"
  "${PROJECT_SOURCE_DIR}/Examples/Cxx")
target_link_libraries(ldSteadyBenchmark PRIVATE LightDiffusion::Filters VTK::CommonDataModel
  VTK::ImagingCore VTK::IOXML VTK::RenderingCore)
add_executable(ldFusedTiles Benchmarks/ldFusedTiles.cxx)
target_include_directories(ldFusedTiles PRIVATE "${PROJECT_SOURCE_DIR}/Filters")
target_link_libraries(ldFusedTiles PRIVATE LightDiffusion::Filters)
include("${CMAKE_CURRENT_SOURCE_DIR}/Benchmarks/Anchors.cmake")

if (LIGHTDIFFUSION_BUILD_PLUGIN)
  add_test(NAME Examples.Propagation
    COMMAND "${LIGHTDIFFUSION_PVPYTHON}" "${PROJECT_SOURCE_DIR}/Examples/propagation.py"
      --plugin "$<TARGET_FILE:LightDiffusion>" --frames 2 --every 200
      --output-dir "${CMAKE_CURRENT_BINARY_DIR}/propagation")
  set_tests_properties(Examples.Propagation PROPERTIES LABELS "rendering;example"
    PASS_REGULAR_EXPRESSION "frame 2: iteration 400")
endif ()

# Memory safety (label memory): the C++ tests under AddressSanitizer + UndefinedBehaviorSanitizer
# in their own build, and one test under valgrind (scripts/sanitize.sh, scripts/valgrind.sh).
find_program(LIGHTDIFFUSION_VALGRIND valgrind)
add_test(NAME Memory.Sanitizers COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/sanitize.sh")
set_tests_properties(Memory.Sanitizers PROPERTIES LABELS "memory" TIMEOUT 2400
  ENVIRONMENT "LIGHTDIFFUSION_ASAN_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}/asan")
if (LIGHTDIFFUSION_VALGRIND)
  add_test(NAME Memory.Valgrind COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/valgrind.sh")
  set_tests_properties(Memory.Valgrind PROPERTIES LABELS "memory" TIMEOUT 1800
    ENVIRONMENT "LIGHTDIFFUSION_BUILD_DIR=${PROJECT_BINARY_DIR}")
endif ()

# The step kernel chosen by measurement is cached per device (ldStepTuning.h): the tests keep
# their cache in the build tree instead of the user's ~/.cache.
get_property(lightdiffusion_all_tests DIRECTORY PROPERTY TESTS)
set_property(TEST ${lightdiffusion_all_tests} APPEND PROPERTY
  ENVIRONMENT "LD_STEP_KERNEL_CACHE=${CMAKE_CURRENT_BINARY_DIR}/step-kernels.txt")
