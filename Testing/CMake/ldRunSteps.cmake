# run(<command> <args>...): runs one step of a script-mode test and stops it with the
# command line when the step fails. Included by the script-mode tests (cmake -P).
function (run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if (NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}")
  endif ()
endfunction ()
