# Tests. Labels: unit, verification (against analytic/empirical references), input (bad input is
# rejected), mpi (2 ranks), slow (only with ./blastfield test --all).
find_package(GTest REQUIRED)
set(PYTHON /usr/bin/python3)
set(BIN $<TARGET_FILE:blastfield-bin>)
set(SRC ${PROJECT_SOURCE_DIR})
set(WORK ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${WORK})
find_program(MPIEXEC_PROGRAM mpirun REQUIRED)
set(MPIRUN ${MPIEXEC_PROGRAM} --allow-run-as-root --oversubscribe --bind-to none -np)

add_executable(dem_verification_tests test_main.cc dem_verification_tests.cc dem_charge_tests.cc
               dem_mesh_tests.cc dem_split_tests.cc dem_crater_tests.cc dem_holes_tests.cc
               dem_isotropic_tests.cc dem_box_contact_tests.cc dem_contact_tests.cc
               dem_polyhedron_tests.cc)
blastfield_target(dem_verification_tests)
target_compile_definitions(dem_verification_tests PRIVATE
  BLASTFIELD_SOURCE_DIR="${SRC}" BLASTFIELD_BINARY_DIR="${WORK}")
target_link_libraries(dem_verification_tests blastfield_coupling GTest::gtest)

function(dem_gtest name filter)
  add_test(NAME ${name} COMMAND dem_verification_tests --gtest_filter=${filter})
  set_tests_properties(${name} PROPERTIES LABELS "verification")
endfunction()
dem_gtest(dem.energy_conservation DemEnergy.*)
dem_gtest(dem.spinning_block DemRigidBody.*)
dem_gtest(dem.direct_shear DemJoint.DirectShear*)
dem_gtest(dem.tension_bar DemJoint.BarSeparates*)
dem_gtest(dem.viscous_boundary DemBoundary.*)
dem_gtest(dem.geostatic_column DemGeostatic.*)
dem_gtest(dem.stability DemStability.*)
dem_gtest(dem.holes DemHoles.*)
dem_gtest(dem.isotropic DemIsotropic.*)
dem_gtest(dem.box_contact DemBoxContact.*)
dem_gtest(dem.contact DemContact.*)
dem_gtest(dem.polyhedron "DemPolyhedron.*:DemVoronoi.*")
add_test(NAME dem.mpi2.verification COMMAND ${MPIRUN} 2 $<TARGET_FILE:dem_verification_tests>
         --gtest_filter=DemEnergy.*:DemBoundary.*:DemGeostatic.*)
set_tests_properties(dem.mpi2.verification PROPERTIES LABELS "verification;mpi")

# Contact detection on 2 ranks: the blast scene whose ejecta meet new neighbours from 8 ms on.
add_test(NAME dem.mpi_contact_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py ${BIN}
         ${SRC} ${WORK} inputs/verification/dem_contact_ejecta.prm --set "End time=0.012")
set_tests_properties(dem.mpi_contact_same_receivers PROPERTIES LABELS "verification;mpi")

add_test(NAME dem.p_wave COMMAND ${PYTHON} ${SRC}/tests/verify_waves.py ${BIN} ${SRC} ${WORK} p)
add_test(NAME dem.s_wave COMMAND ${PYTHON} ${SRC}/tests/verify_waves.py ${BIN} ${SRC} ${WORK} s)
set_tests_properties(dem.p_wave dem.s_wave PROPERTIES LABELS "verification")
add_test(NAME dem.mpi_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py ${BIN} ${SRC}
         ${WORK} inputs/verification/dem_p_wave.prm --set "End time=0.012"
         --set "Output/Write snapshots=false")
set_tests_properties(dem.mpi_same_receivers PROPERTIES LABELS "verification;mpi")

# The input path's rules form by form: numbers, the registry against deal.II's patterns, and
# the data files (stations, time tables, gmsh meshes) truncated, binary, empty or malformed.
add_executable(io_input_tests io_input_tests.cc)
blastfield_target(io_input_tests)
target_compile_definitions(io_input_tests PRIVATE
  BLASTFIELD_SOURCE_DIR="${SRC}" BLASTFIELD_BINARY_DIR="${WORK}")
target_link_libraries(io_input_tests blastfield_io GTest::gtest GTest::gtest_main)
add_test(NAME input.forms COMMAND io_input_tests)
set_tests_properties(input.forms PROPERTIES LABELS "input;unit")

# The ledger's compensated sum (io::RunningSum) against sums of known value.
add_executable(io_ledger_tests io_ledger_tests.cc)
blastfield_target(io_ledger_tests)
target_link_libraries(io_ledger_tests blastfield_io GTest::gtest GTest::gtest_main)
add_test(NAME io.ledger_sums COMMAND io_ledger_tests)
set_tests_properties(io.ledger_sums PROPERTIES LABELS "unit")

# The input fuzzer: 1e4 mutated scenes in the default tier, 1e6 in the slow one; 0 crashes, 0 hangs,
# and a sample of its rejections through the real command line, each an exit 2 with a message.
add_executable(fuzz_input fuzz_input.cc)
blastfield_target(fuzz_input)
target_link_libraries(fuzz_input blastfield_coupling)
add_test(NAME input.fuzz COMMAND ${PYTHON} ${SRC}/tests/verify_fuzz.py $<TARGET_FILE:fuzz_input>
         ${BIN} ${SRC} ${WORK} 10000 20)
set_tests_properties(input.fuzz PROPERTIES LABELS "input")
add_test(NAME input.fuzz_long COMMAND ${PYTHON} ${SRC}/tests/verify_fuzz.py
         $<TARGET_FILE:fuzz_input> ${BIN} ${SRC} ${WORK} 1000000 100)
set_tests_properties(input.fuzz_long PROPERTIES LABELS "input;slow")

# Bad input: exit code 2 and a message that names the parameter (one test per case).
set(P_WAVE ${SRC}/inputs/verification/dem_p_wave.prm)
function(input_error name)
  cmake_parse_arguments(E "" "" "EXPECT;ARGS" ${ARGN})
  add_test(NAME input.${name} COMMAND ${PYTHON} ${SRC}/tests/expect_error.py ${E_EXPECT} --
           ${BIN} ${E_ARGS})
  set_tests_properties(input.${name} PROPERTIES LABELS "input")
endfunction()
set(TWO_HOLES ${SRC}/inputs/verification/dem_two_holes.prm)
input_error(holes_wrong_column EXPECT "Charge/Holes file" "line 1" "column 'burden_m'" "hole, x_m"
            ARGS check ${TWO_HOLES} --set "Charge/Holes file=${SRC}/tests/data/holes_wrong_column.csv")
input_error(holes_outside_domain EXPECT "Charge/Holes file" "hole H2" "inside the block domain"
            ARGS check ${TWO_HOLES} --set "Charge/Holes file=${SRC}/tests/data/holes_outside.csv")
input_error(holes_and_position EXPECT "Charge/Position" "holes file" "would be ignored"
            ARGS check ${TWO_HOLES} --set "Charge/Position=1,1,1")
input_error(isotropic_manual_stiffness EXPECT "Rock/Elasticity" "isotropic" "Stiffness calibration = manual"
            ARGS check ${P_WAVE} --set "Rock/Elasticity=isotropic" --set "Blocks/Stiffness calibration=manual"
            --set "Blocks/Normal stiffness=1e10" --set "Blocks/Shear stiffness=1e10")
input_error(contact_periodic EXPECT "Boundaries/xmin" "periodic" "contact detection"
            ARGS check ${SRC}/inputs/verification/dem_contact_block.prm
            --set "Boundaries/xmin=periodic" --set "Boundaries/xmax=periodic")
input_error(contact_restitution EXPECT "Contact detection/Restitution" "0.1" "[0.15, 1]"
            ARGS check ${SRC}/inputs/verification/dem_contact_block.prm
            --set "Contact detection/Restitution=0.1")
input_error(unknown_elasticity EXPECT "Rock/Elasticity" "'isotropy'" "lattice"
            ARGS check ${P_WAVE} --set "Rock/Elasticity=isotropy")
input_error(unknown_key EXPECT "Rock/Densty" "Did you mean 'Rock/Density'"
            ARGS check ${P_WAVE} --set "Rock/Densty=2600")
input_error(wrong_type EXPECT "Rock/Density" "'abc'" "a number in"
            ARGS check ${P_WAVE} --set "Rock/Density=abc")
input_error(out_of_range EXPECT "Rock/Poisson's ratio" "'0.7'" "[0, 0.49]"
            ARGS check ${P_WAVE} --set "Rock/Poisson's ratio=0.7")
input_error(bad_selection EXPECT "Boundaries/zmin" "sticky" "free, fixed, viscous, periodic"
            ARGS check ${P_WAVE} --set "Boundaries/zmin=sticky")
input_error(missing_scene_file EXPECT "scene file" "no_such_scene.prm" "must exist"
            ARGS run ${SRC}/inputs/no_such_scene.prm)
input_error(missing_stations_file EXPECT "Output/Stations file" "nowhere.stations"
            ARGS check ${P_WAVE} --set "Output/Stations file=nowhere.stations")
input_error(receiver_outside_domain EXPECT "Output/Stations file" "outside" "inside the block domain"
            ARGS check ${P_WAVE} --set "Output/Stations file=${SRC}/tests/data/outside.stations")
input_error(time_step_above_critical EXPECT "Time step/Time step" "critical time step"
            ARGS run ${P_WAVE} --set "Time step/Time step=1e-3")
input_error(unknown_section_in_file EXPECT "bad_section.prm, line 4" "Blocks/Rokc"
            ARGS check ${SRC}/tests/data/bad_section.prm)
input_error(unclosed_subsection EXPECT "unclosed.prm" "never closed"
            ARGS check ${SRC}/tests/data/unclosed.prm)
input_error(periodic_without_partner EXPECT "Boundaries/xmax" "periodic"
            ARGS check ${P_WAVE} --set "Boundaries/xmax=free")
input_error(domain_inverted EXPECT "Blocks/Domain max" "exceed"
            ARGS check ${P_WAVE} --set "Blocks/Domain max=0.5,0.5,-1")
# Numbers in forms the parser refuses (one rule for every number, io/number.h): the message
# says which form, never deal.II's or the C++ library's own.
input_error(hex_float EXPECT "End time" "0x1p-3" "hexadecimal" "allowed is a number in"
            ARGS check ${SRC}/inputs/default.prm --set "End time=0x1p-3")
input_error(subnormal EXPECT "End time" "1e-320" "too small" ARGS check ${SRC}/inputs/default.prm
            --set "End time=1e-320")
input_error(overflow EXPECT "Rock/Density" "1e400" "too large" ARGS check ${P_WAVE}
            --set "Rock/Density=1e400")
input_error(comma_in_file EXPECT "comma_in_file.prm, line 4" "Rock/Density" "2,650" "comma"
            ARGS check ${SRC}/tests/data/comma_in_file.prm)
# A scene too large for the machine's memory is refused before it is built (it was killed).
input_error(far_field_too_large EXPECT "Far field/Maximum cell size" "GiB" "memory"
            ARGS check ${SRC}/inputs/default.prm --set "Far field/Maximum cell size=1")
input_error(dem_too_large EXPECT "Blocks/Subdivisions" "GiB" ARGS check ${P_WAVE}
            --set "Blocks/Subdivisions=300,300,300")
input_error(scene_is_a_folder EXPECT "scene file" "not a folder" ARGS check ${SRC}/inputs)
input_error(bad_set_syntax EXPECT "--set" "Section/Key=value"
            ARGS check ${P_WAVE} --set "Rock/Density")

# The command line itself: check and params succeed and say what matters.
add_test(NAME cli.relative_paths COMMAND ${PYTHON} ${SRC}/tests/verify_relative_paths.py ${SRC}
         ${CMAKE_BINARY_DIR} ${WORK})
set_tests_properties(cli.relative_paths PROPERTIES LABELS "unit")
add_test(NAME cli.check COMMAND ${BIN} check ${P_WAVE})
set_tests_properties(cli.check PROPERTIES LABELS "unit"
  PASS_REGULAR_EXPRESSION "critical step +9\\.24[0-9]*e-05 s")
add_test(NAME cli.params COMMAND ${BIN} params)
set_tests_properties(cli.params PROPERTIES LABELS "unit" PASS_REGULAR_EXPRESSION "Young's modulus = 18000000000")

# Far field (fem/): the verification driver prints traces as JSON for fem/tools/fem_verify.py
# (the same scenes also run with ./blastfield run: cli.fem_run checks that path).
set(FEM_CHECK $<TARGET_FILE:blastfield-fem-check>)
foreach(kind selfcheck sharpe absorbing cfl mpi newmark geostatic convergence lysmer oblique layered
        rayleigh gmsh)
  add_test(NAME fem.${kind} COMMAND ${PYTHON} ${SRC}/tests/verify_fem.py ${FEM_CHECK} ${SRC} ${WORK} ${kind})
  set_tests_properties(fem.${kind} PROPERTIES LABELS "verification")
endforeach()
set_tests_properties(fem.mpi PROPERTIES LABELS "verification;mpi")
add_test(NAME fem.lamb COMMAND ${PYTHON} ${SRC}/tests/verify_fem.py ${FEM_CHECK} ${SRC} ${WORK} lamb)
set_tests_properties(fem.lamb PROPERTIES LABELS "verification;slow;mpi")

# The far field through the real command line: the output contract and its bad input.
set(FEM_SHARPE ${SRC}/inputs/verification/fem_sharpe.prm)
add_test(NAME cli.fem_run COMMAND ${PYTHON} ${SRC}/tests/verify_outputs.py ${BIN} ${WORK}
         ${FEM_SHARPE} fem --set "End time=0.001")
add_test(NAME cli.dem_run COMMAND ${PYTHON} ${SRC}/tests/verify_outputs.py ${BIN} ${WORK}
         ${P_WAVE} dem --set "End time=0.005")
set_tests_properties(cli.fem_run cli.dem_run PROPERTIES LABELS "unit")
# Far-field snapshots at the cell vertices: the full snapshot's values there.
add_test(NAME cli.fem_snapshot_points COMMAND ${PYTHON} ${SRC}/tests/verify_snapshot_points.py
         ${BIN} ${WORK} ${FEM_SHARPE})
set_tests_properties(cli.fem_snapshot_points PROPERTIES LABELS "unit")
input_error(fem_receiver_outside_mesh EXPECT "Output/Stations file" "inside the far-field mesh"
            ARGS check ${FEM_SHARPE} --set "Output/Stations file=${SRC}/tests/data/outside.stations")
input_error(fem_time_step_above_critical EXPECT "Far field/Time step" "critical"
            ARGS check ${FEM_SHARPE} --set "Far field/Time step/Time step=1e-3")

# Multi-scale blocks and the explosive source (issue 3).
dem_gtest(dem.charge DemCharge.*)
dem_gtest(dem.mesh_level_rule DemMesh.*)
dem_gtest(dem.split DemSplit.*)
dem_gtest(dem.crater_measure DemCrater.*)
add_test(NAME dem.delays_superposition COMMAND ${PYTHON} ${SRC}/tests/verify_delays.py ${BIN}
         ${SRC} ${WORK})
set_tests_properties(dem.delays_superposition PROPERTIES LABELS "verification;report")
add_test(NAME dem.level_change_reflection COMMAND ${PYTHON} ${SRC}/tests/verify_level_change.py
         ${BIN} ${SRC} ${WORK})
set_tests_properties(dem.level_change_reflection PROPERTIES LABELS "verification")
# The isotropic rock (issue 11) keeps the level change's 2%, splits and breaks with a closing
# ledger, and gives the same bits on 2 ranks through splits.
add_test(NAME dem.level_change_reflection_isotropic COMMAND ${PYTHON}
         ${SRC}/tests/verify_level_change.py ${BIN} ${SRC} ${WORK} --set "Rock/Elasticity=isotropic")
add_test(NAME dem.ledger_convergence_isotropic COMMAND ${PYTHON}
         ${SRC}/tests/verify_ledger_convergence.py ${BIN} ${SRC} ${WORK} 0.005
         --set "Rock/Elasticity=isotropic")
set_tests_properties(dem.level_change_reflection_isotropic dem.ledger_convergence_isotropic
                     PROPERTIES LABELS "verification")
add_test(NAME dem.mpi_isotropic_split_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py
         ${BIN} ${SRC} ${WORK} inputs/paper/cavity_pressure_refined.prm
         --set "Self splitting/Enabled=true" --set "Self splitting/Maximum level=6"
         --set "End time=0.0002" --set "Output/Write snapshots=false" --set "Rock/Elasticity=isotropic")
set_tests_properties(dem.mpi_isotropic_split_same_receivers PROPERTIES LABELS "verification;mpi")
# Voronoi blocks that split (4368 -> 5691 blocks): every rank builds and splits the same cells.
add_test(NAME dem.mpi_voronoi_split_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py
         ${BIN} ${SRC} ${WORK} inputs/paper/cavity_pressure_refined.prm
         --set "Self splitting/Enabled=true" --set "Self splitting/Maximum level=4"
         --set "End time=0.0002" --set "Output/Write snapshots=false" --set "Rock/Elasticity=isotropic"
         --set "Blocks/Geometry=voronoi")
set_tests_properties(dem.mpi_voronoi_split_same_receivers PROPERTIES LABELS "verification;mpi")
add_test(NAME dem.mpi_charge_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py ${BIN}
         ${SRC} ${WORK} inputs/paper/cavity_pressure_refined.prm --set "End time=0.0005"
         --set "Output/Write snapshots=false")
set_tests_properties(dem.mpi_charge_same_receivers PROPERTIES LABELS "verification;mpi")
add_test(NAME dem.mpi_split_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py ${BIN}
         ${SRC} ${WORK} inputs/paper/cavity_pressure_refined.prm --set "Self splitting/Enabled=true"
         --set "Self splitting/Maximum level=6" --set "End time=0.0002"
         --set "Output/Write snapshots=false")
set_tests_properties(dem.mpi_split_same_receivers PROPERTIES LABELS "verification;mpi")
# The same with softening joints: their slip travels with the split's gathered joint states.
add_test(NAME dem.mpi_split_softening_same_receivers COMMAND ${PYTHON} ${SRC}/tests/verify_mpi.py
         ${BIN} ${SRC} ${WORK} inputs/paper/cavity_pressure_refined.prm
         --set "Self splitting/Enabled=true" --set "Self splitting/Maximum level=6"
         --set "Rock/Shear fracture energy=1200" --set "End time=0.0002"
         --set "Output/Write snapshots=false")
set_tests_properties(dem.mpi_split_softening_same_receivers PROPERTIES LABELS "verification;mpi;slow")
# The cavity against the static elastic cavity (Lame), and breaking rock giving way below it.
add_test(NAME dem.cavity_static COMMAND ${PYTHON} ${SRC}/tests/verify_cavity_static.py ${BIN}
         ${SRC} ${WORK})
set_tests_properties(dem.cavity_static PROPERTIES LABELS "verification")
# The block lattice's directivity: isotropic at nu = 0, the documented factor 2 at nu = 0.25.
add_test(NAME dem.lattice_directivity COMMAND ${PYTHON} ${SRC}/tests/verify_directivity.py ${BIN}
         ${SRC} ${WORK})
set_tests_properties(dem.lattice_directivity PROPERTIES LABELS "verification")
# The isotropic rock's self-splitting zone on Voronoi blocks: round (boxes make a cross).
add_test(NAME dem.split_isotropy_voronoi COMMAND ${PYTHON} ${SRC}/tests/verify_split_isotropy.py
         ${BIN} ${SRC} ${WORK})
set_tests_properties(dem.split_isotropy_voronoi PROPERTIES LABELS "verification")
add_test(NAME dem.crater_reduced COMMAND ${PYTHON} ${SRC}/tests/verify_crater.py ${BIN} ${SRC}
         ${WORK})
set_tests_properties(dem.crater_reduced PROPERTIES LABELS "verification")
add_test(NAME dem.crater_table1 COMMAND ${PYTHON} ${SRC}/tests/verify_crater_table.py ${BIN} ${SRC}
         ${WORK})
set_tests_properties(dem.crater_table1 PROPERTIES LABELS "verification;slow")
# The ledger's remainder is truncation error: it falls as the time step is halved, on a violent
# scene (gas, breakage, sliding) and through self-splitting.
add_test(NAME dem.ledger_convergence COMMAND ${PYTHON} ${SRC}/tests/verify_ledger_convergence.py
         ${BIN} ${SRC} ${WORK} 0.005)
add_test(NAME dem.ledger_convergence_split COMMAND ${PYTHON}
         ${SRC}/tests/verify_ledger_convergence.py ${BIN} ${SRC} ${WORK} 0.0006
         --set "Self splitting/Enabled=true" --set "Self splitting/Maximum level=4")
set_tests_properties(dem.ledger_convergence PROPERTIES LABELS "verification")
set_tests_properties(dem.ledger_convergence_split PROPERTIES LABELS "verification;slow")

# The coupled scheme (issue 9): the DEM box tied into the far field, one staggered explicit run.
set(COUPLED_P_WAVE ${SRC}/inputs/verification/coupled_p_wave.prm)
add_test(NAME cli.coupled_run COMMAND ${PYTHON} ${SRC}/tests/verify_outputs.py ${BIN} ${WORK}
         ${COUPLED_P_WAVE} coupled --set "End time=0.003" --set "Output/Write snapshots=true")
set_tests_properties(cli.coupled_run PROPERTIES LABELS "unit")
foreach(mode p_wave rest stability)
  add_test(NAME coupled.${mode} COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC}
           ${WORK} ${mode})
  set_tests_properties(coupled.${mode} PROPERTIES LABELS "verification")
endforeach()
add_test(NAME coupled.mpi COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC} ${WORK} mpi)
set_tests_properties(coupled.mpi PROPERTIES LABELS "verification;mpi")
# Bad coupled scenes are rejected before the run, naming the parameter.
input_error(coupled_box_outside EXPECT "Blocks/Domain min" "inside the far field's domain"
            ARGS check ${COUPLED_P_WAVE} --set "Blocks/Domain min=0,0,-200")
input_error(coupled_without_far_field EXPECT "Model" "coupled" "both the DEM box"
            ARGS check ${P_WAVE} --set "Model=coupled")
input_error(coupled_far_field_mesh EXPECT "Far field/Mesh" "box"
            ARGS check ${COUPLED_P_WAVE} --set "Far field/Mesh=shell")
input_error(coupled_receiver_outside EXPECT "Output/Stations file" "far-field mesh"
            ARGS check ${COUPLED_P_WAVE} --set "Output/Stations file=${SRC}/inputs/verification/fem_sharpe.stations")
input_error(coupled_thin_far_field EXPECT "Far field/Domain min" "at least one coarse block"
            ARGS check ${COUPLED_P_WAVE} --set "Far field/Domain min=0,0,-40.5")
# Outputs on simulated time: even receiver samples after self-splitting shortens the step.
add_test(NAME dem.sampling_after_split COMMAND ${PYTHON} ${SRC}/tests/verify_sampling.py ${BIN}
         ${SRC} ${WORK})
set_tests_properties(dem.sampling_after_split PROPERTIES LABELS "verification")
add_test(NAME coupled.energy COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC} ${WORK} energy)
set_tests_properties(coupled.energy PROPERTIES LABELS "verification")
add_test(NAME coupled.energy_long COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC}
         ${WORK} energy_long)
set_tests_properties(coupled.energy_long PROPERTIES LABELS "verification;slow")
add_test(NAME coupled.breaking COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC} ${WORK}
         breaking)
set_tests_properties(coupled.breaking PROPERTIES LABELS "verification")
# Test 5 where both parts are the same continuum: the isotropic rock, the far field damped as
# the joints are.
add_test(NAME coupled.breaking_isotropic COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN}
         ${SRC} ${WORK} breaking_isotropic)
set_tests_properties(coupled.breaking_isotropic PROPERTIES LABELS "verification")
# Elastic equivalence (issue 9 test 4) and the ledger against the pure DEM's (test 3): coupled at
# m = 19 and m = 1, far field alone, pure DEM, 10^4 DEM steps (slow: about 11 min).
add_test(NAME coupled.equivalence COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC}
         ${WORK} equivalence)
set_tests_properties(coupled.equivalence PROPERTIES LABELS "verification;slow")
# Sharpe through the coupled model (issue 9 test 2), and the cavity of blocks' convergence (slow).
add_test(NAME coupled.sharpe COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC} ${WORK} sharpe)
set_tests_properties(coupled.sharpe PROPERTIES LABELS "verification")
add_test(NAME coupled.sharpe_convergence COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC}
         ${WORK} sharpe_convergence)
set_tests_properties(coupled.sharpe_convergence PROPERTIES LABELS "verification;slow")
add_test(NAME coupled.split COMMAND ${PYTHON} ${SRC}/tests/verify_coupled.py ${BIN} ${SRC} ${WORK} split)
set_tests_properties(coupled.split PROPERTIES LABELS "verification")

# The engineering report of a run (./blastfield report): its own tests, beside its code.
include(${CMAKE_CURRENT_SOURCE_DIR}/report_tests.cmake OPTIONAL)

# The longest tests start first (a clean clone has no ctest cost data to schedule by): measured
# seconds on one core.
foreach(t coupled.mpi:276 dem.split_isotropy_voronoi:180 dem.crater_reduced:120 coupled.breaking:74 coupled.breaking_isotropic:100 coupled.sharpe:40 dem.mpi_split_same_receivers:74
          dem.mpi_isotropic_split_same_receivers:74 dem.ledger_convergence_isotropic:35
          fem.newmark:69 fem.oblique:45 input.fuzz:40 dem.ledger_convergence:35 dem.cavity_static:28
          coupled.energy:24 coupled.split:22 fem.convergence:22 fem.mpi:50)
  string(REPLACE ":" ";" pair ${t})
  list(GET pair 0 name)
  list(GET pair 1 seconds)
  if(TEST ${name})
    set_tests_properties(${name} PROPERTIES COST ${seconds})
  endif()
endforeach()
