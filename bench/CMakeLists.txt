# bench: throughput figures as JSON (./blastfield bench); never a timed test.
add_executable(blastfield-bench dem_bench.cc fem_bench.cc)
blastfield_target(blastfield-bench)
target_link_libraries(blastfield-bench blastfield_dem blastfield_fem blastfield_io)
