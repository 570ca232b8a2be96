# Joins the OpenCL kernel sources into the one program source that the library embeds. Run at
# build time by the custom command in Filters/CMakeLists.txt:
#   cmake -DOUTPUT=<joined.cl> -DINPUTS=<a.cl;b.cl;...> -P ldJoinKernels.cmake
# The files are joined in the order given. A #line directive before each makes the OpenCL
# compiler's messages name the file and its line instead of a line of the joined source.
if (NOT OUTPUT OR NOT INPUTS)
  message(FATAL_ERROR "ldJoinKernels.cmake: OUTPUT and INPUTS are required")
endif ()
set(joined "")
foreach (input IN LISTS INPUTS)
  file(READ "${input}" text)
  if (NOT text MATCHES "\n$")
    string(APPEND text "\n")
  endif ()
  get_filename_component(name "${input}" NAME)
  string(APPEND joined "#line 1 \"Kernels/${name}\"\n${text}")
endforeach ()
file(WRITE "${OUTPUT}" "${joined}")
