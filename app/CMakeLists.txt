# app: the blastfield command line, driven by the ./blastfield script at the repository root.
add_executable(blastfield-bin main.cc)
blastfield_target(blastfield-bin)
target_link_libraries(blastfield-bin blastfield_coupling)
