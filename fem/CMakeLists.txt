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
if(BLASTFIELD_SANITIZE)
  # deal.II 9.4's FEEvaluation::read_dof_values binds a reference to a null pointer for the
  # components of a non-block vector (fe_evaluation.h:4169, never read): its own undefined
  # behaviour, instantiated in this one file. The null check is off here only.
  set_source_files_properties(elastic_operator.cc PROPERTIES COMPILE_OPTIONS -fno-sanitize=null)
endif()
