# Embeds the joined OpenCL program source as a C string, without VTK, for the VTK-free core
# library (LightDiffusionCore). Run at build time by the custom command in Filters/CMakeLists.txt:
#   cmake -DINPUT=<joined.cl> -DOUTPUT=<file.cxx> -P ldEmbedKernels.cmake
# The bytes are written as a brace-enclosed array (no string-literal length limits).
if (NOT INPUT OR NOT OUTPUT)
  message(FATAL_ERROR "ldEmbedKernels.cmake: INPUT and OUTPUT are required")
endif ()
file(READ "${INPUT}" hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "((0x[0-9a-f][0-9a-f],){24})" "\\1\n" bytes "${bytes}")
file(WRITE "${OUTPUT}"
  "// Generated from Kernels/*.cl by CMake/ldEmbedKernels.cmake; do not edit.\n"
  "#include \"ldKernels.h\"\n"
  "static const char ldKernelsBytes[] = {\n${bytes}0x00 };\n"
  "const char* ldKernels = ldKernelsBytes;\n")
