# Runs the README's pvpython example as written. Its paths are those of a checkout with the
# build in build/, so the example runs in WORK_DIR with build/ and Data/ linked there.
#   cmake -DREADME=... -DBUILD_DIR=... -DDATA_DIR=... -DWORK_DIR=... -DPVPYTHON=...
#         -P RunReadmePython.cmake
# The example is the README block between "<!-- begin readme-snippet: example.py -->" and
# "<!-- end readme-snippet -->" (ExtractReadmeSnippets.cmake).
cmake_minimum_required(VERSION 3.16)
file(REMOVE_RECURSE "${WORK_DIR}")
include("${CMAKE_CURRENT_LIST_DIR}/ExtractReadmeSnippets.cmake")
extract_readme_snippets("${README}" "${WORK_DIR}" REQUIRE example.py)
file(CREATE_LINK "${BUILD_DIR}" "${WORK_DIR}/build" SYMBOLIC)
file(CREATE_LINK "${DATA_DIR}" "${WORK_DIR}/Data" SYMBOLIC)
execute_process(COMMAND "${PVPYTHON}" example.py WORKING_DIRECTORY "${WORK_DIR}"
  RESULT_VARIABLE rc)
if (NOT rc EQUAL 0)
  message(FATAL_ERROR "the README's pvpython example failed (${rc})")
endif ()
