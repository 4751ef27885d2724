# fem: the deal.II far field (explicit spectral-element elastodynamics, Lysmer dashpots,
# receivers). Only elastic_operator.cc includes deal.II's matrix-free headers.
add_library(blastfield_fem STATIC fem_parameters.cc elastic_operator.cc fem_model.cc
            central_difference.cc newmark.cc geostatic.cc fem_output.cc far_field_interface.cc)
blastfield_target(blastfield_fem)
target_link_libraries(blastfield_fem blastfield_io Eigen3::Eigen MPI::MPI_C)

# Verification driver for far-field scenes: runs a scene (also runnable with Model = fem through
# ./blastfield run) and prints receiver traces and figures as JSON for fem/tools/fem_verify.py.
add_executable(blastfield-fem-check tools/fem_check.cc)
blastfield_target(blastfield-fem-check)
target_link_libraries(blastfield-fem-check blastfield_fem)
