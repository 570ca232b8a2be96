# The anchors of the steady state (ldAnchorBenchmark, Testing/Benchmarks/anchors.py): built when
# hypre is found (Debian's libhypre-dev, scripts/install-deps.sh installs it), so that the
# project builds without it. hypre ships no CMake or pkg-config file: its header and library
# are found by name, and MPI (Debian's hypre is built with Open MPI) through FindMPI.
set(LIGHTDIFFUSION_ANCHORS "AUTO" CACHE STRING
  "Build the hypre anchor benchmark: AUTO (when hypre is found), ON (required) or OFF")
set_property(CACHE LIGHTDIFFUSION_ANCHORS PROPERTY STRINGS AUTO ON OFF)
if (NOT LIGHTDIFFUSION_ANCHORS STREQUAL "OFF")
  find_path(LIGHTDIFFUSION_HYPRE_INCLUDE_DIR HYPRE_struct_ls.h PATH_SUFFIXES hypre)
  find_library(LIGHTDIFFUSION_HYPRE_LIBRARY NAMES HYPRE)
  find_package(MPI COMPONENTS C QUIET)
  if (LIGHTDIFFUSION_HYPRE_INCLUDE_DIR AND LIGHTDIFFUSION_HYPRE_LIBRARY AND MPI_C_FOUND)
    add_executable(ldAnchorBenchmark Benchmarks/ldAnchorBenchmark.cxx
      Benchmarks/ldAnchorHypre.cxx Benchmarks/ldAnchorSystem.cxx)
    target_include_directories(ldAnchorBenchmark PRIVATE "${PROJECT_SOURCE_DIR}/Filters"
      "${PROJECT_SOURCE_DIR}/Examples/Cxx" "${PROJECT_SOURCE_DIR}/Testing/Cxx"
      "${LIGHTDIFFUSION_HYPRE_INCLUDE_DIR}")
    target_link_libraries(ldAnchorBenchmark PRIVATE LightDiffusion::Filters VTK::CommonDataModel
      VTK::ImagingCore VTK::IOXML VTK::RenderingCore "${LIGHTDIFFUSION_HYPRE_LIBRARY}" MPI::MPI_C)
    # The C API only: without these mpi.h pulls in MPI's C++ bindings and their library.
    target_compile_definitions(ldAnchorBenchmark PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
    # Agreement on the same matrices, small sizes; no timing is asserted.
    add_test(NAME Benchmarks.AnchorAgreement
      COMMAND ldAnchorBenchmark --check --cases hard:32,ct:0.5 --repeats 1
        --ct "${PROJECT_SOURCE_DIR}/Data/lung-airway.vti")
    set_tests_properties(Benchmarks.AnchorAgreement PROPERTIES LABELS "benchmark;verification"
      TIMEOUT 600 SKIP_RETURN_CODE 125)
  elseif (LIGHTDIFFUSION_ANCHORS STREQUAL "ON")
    message(FATAL_ERROR "LIGHTDIFFUSION_ANCHORS is ON but hypre (HYPRE_struct_ls.h, libHYPRE) "
      "or MPI was not found: install libhypre-dev (scripts/install-deps.sh).")
  else ()
    message(STATUS "hypre not found: ldAnchorBenchmark and Benchmarks.AnchorAgreement are not built.")
  endif ()
endif ()
