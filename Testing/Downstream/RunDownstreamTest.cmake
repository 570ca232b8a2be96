# Installs the project into a scratch prefix, builds a downstream project against it with
# find_package(LightDiffusion), and runs the result.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -P RunDownstreamTest.cmake
# Optional:
#   -DREADME=FILE        instead of SOURCE_DIR: the project is the README's C++ example. Every
#                        block between "<!-- begin readme-snippet: NAME -->" and
#                        "<!-- end readme-snippet -->" is written, without its code fence, to
#                        WORK_DIR/source/NAME (ExtractReadmeSnippets.cmake), and that is built.
#   -DEXECUTABLE=NAME    the program to run from the downstream build (default: downstream).
#   -DRUN_ARGS=a,b,...   its arguments, comma-separated.
cmake_minimum_required(VERSION 3.16)
file(REMOVE_RECURSE "${WORK_DIR}")
include("${CMAKE_CURRENT_LIST_DIR}/../CMake/ldRunSteps.cmake")
if (DEFINED README)
  include("${CMAKE_CURRENT_LIST_DIR}/ExtractReadmeSnippets.cmake")
  set(SOURCE_DIR "${WORK_DIR}/source")
  extract_readme_snippets("${README}" "${SOURCE_DIR}" REQUIRE CMakeLists.txt)
endif ()
if (NOT DEFINED EXECUTABLE)
  set(EXECUTABLE downstream)
endif ()
set(run_args "")
if (DEFINED RUN_ARGS)
  string(REPLACE "," ";" run_args "${RUN_ARGS}")
endif ()
run("${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${WORK_DIR}/prefix")
run("${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${WORK_DIR}/build"
  "-DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix")
run("${CMAKE_COMMAND}" --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/${EXECUTABLE}" ${run_args})
