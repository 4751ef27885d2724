# coupling: scene assembly and the time loop; the only library that sees dem/ and fem/.
add_library(blastfield_coupling STATIC scene.cc dem_part.cc fem_part.cc interface.cc
            coupled_scene.cc scene_input.cc)
blastfield_target(blastfield_coupling)
target_link_libraries(blastfield_coupling blastfield_dem blastfield_fem blastfield_io)
