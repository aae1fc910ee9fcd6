# The sources follow .clang-format (scripts/format.sh formats them; run it
# before committing): style.format fails listing the files that would
# change, and is skipped (77) without clang-format 14 or a git checkout.
add_test(NAME style.format COMMAND ${CMAKE_SOURCE_DIR}/scripts/format.sh --check)
set_tests_properties(style.format PROPERTIES SKIP_RETURN_CODE 77 LABELS style)
