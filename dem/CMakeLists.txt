# dem: the multi-scale block DEM (paper section 2-3). Only block_mesh.cc sees deal.II's grid
# classes; the time loop runs on flat arrays.
add_library(blastfield_dem STATIC explosive_gas.cc dem_parameters.cc holes_file.cc charge_schedule.cc
            block_mesh.cc voronoi_mesh.cc partition.cc volumetric_coupling.cc
            contact_detection.cc box_contact.cc dem_model.cc crater.cc polyhedron.cc voronoi.cc)
# GCC 12 reports a false maybe-uninitialized inside Eigen's AVX-512 code at -march=native.
set_source_files_properties(dem_model.cc voronoi_mesh.cc volumetric_coupling.cc
                            PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
blastfield_target(blastfield_dem)
target_link_libraries(blastfield_dem blastfield_io Eigen3::Eigen MPI::MPI_C)
