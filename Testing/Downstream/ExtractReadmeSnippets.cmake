# extract_readme_snippets(<readme> <destination> [REQUIRE <name>]): writes every block of
# <readme> that lies between
#   <!-- begin readme-snippet: NAME -->
#   ```lang
#   ...
#   ```
#   <!-- end readme-snippet -->
# to <destination>/NAME, without the code fence lines, exactly as a reader would copy it.
# Fails when a begin marker has no end marker or no code fence, when two snippets have one
# name, or when no snippet is named <name> (REQUIRE). The markers are HTML comments: Markdown
# hides them.
function (extract_readme_snippets readme destination)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "REQUIRE" "")
  file(READ "${readme}" text)
  set(begin_tag "<!-- begin readme-snippet: ")
  set(end_tag "<!-- end readme-snippet -->")
  set(fence "```")
  set(names "")
  while (TRUE)
    string(FIND "${text}" "${begin_tag}" at)
    if (at EQUAL -1)
      break ()
    endif ()
    string(LENGTH "${begin_tag}" tag_length)
    math(EXPR at "${at} + ${tag_length}")
    string(SUBSTRING "${text}" ${at} -1 text)
    string(FIND "${text}" " -->" name_end)
    string(SUBSTRING "${text}" 0 ${name_end} name)
    if (NOT name MATCHES "^[A-Za-z0-9_.-]+$")
      message(FATAL_ERROR "${readme}: snippet name '${name}' is not a plain file name")
    endif ()
    string(FIND "${text}" "${end_tag}" block_end)
    if (block_end EQUAL -1)
      message(FATAL_ERROR "${readme}: snippet ${name} has no '${end_tag}'")
    endif ()
    string(SUBSTRING "${text}" 0 ${block_end} block)
    string(LENGTH "${end_tag}" end_length)
    math(EXPR rest "${block_end} + ${end_length}")
    string(SUBSTRING "${text}" ${rest} -1 text)
    # The code: from the line after the opening fence to the closing fence.
    string(FIND "${block}" "${fence}" open)
    string(FIND "${block}" "${fence}" close REVERSE)
    if (open EQUAL -1 OR close EQUAL open)
      message(FATAL_ERROR "${readme}: snippet ${name} holds no fenced code block")
    endif ()
    string(SUBSTRING "${block}" ${open} -1 code)
    string(FIND "${code}" "\n" line_end)
    math(EXPR code_start "${open} + ${line_end} + 1")
    math(EXPR code_length "${close} - ${code_start}")
    string(SUBSTRING "${block}" ${code_start} ${code_length} code)
    if (name IN_LIST names)
      message(FATAL_ERROR "${readme}: two snippets are named ${name}")
    endif ()
    list(APPEND names "${name}")
    file(WRITE "${destination}/${name}" "${code}")
    message(STATUS "README snippet ${name} -> ${destination}/${name}")
  endwhile ()
  if (arg_REQUIRE AND NOT arg_REQUIRE IN_LIST names)
    message(FATAL_ERROR "${readme}: no snippet named ${arg_REQUIRE} (found: ${names})")
  endif ()
endfunction ()
