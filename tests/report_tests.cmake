# The engineering report (./blastfield report, tools/report/, docs/report.md): its analysis, fits,
# verdicts, figures and files on synthetic run folders with exact references, bad input, and one
# short real run through the program. Python only: no C++ build needed except for end_to_end.
foreach(mode analysis fit verdicts numbers render sac bad_input)
  add_test(NAME report.${mode} COMMAND ${PYTHON} ${SRC}/tests/verify_report.py ${mode} ${SRC} ${WORK})
  set_tests_properties(report.${mode} PROPERTIES LABELS "report")
endforeach()
add_test(NAME report.end_to_end COMMAND ${PYTHON} ${SRC}/tests/verify_report.py end_to_end ${SRC}
         ${WORK} ${BIN})
set_tests_properties(report.end_to_end PROPERTIES LABELS "report")
