# Google Benchmark suites; read them on Release builds only, as ratios to BM_BareFftw.
find_package(benchmark REQUIRED)
add_executable(drn_bench bench_chain.cpp)
target_link_libraries(drn_bench PRIVATE benchmark::benchmark PkgConfig::FFTW3F Threads::Threads drn_options)
# Planner cost per UAV per slot (six UAVs, box city), read as a ratio to BM_OneCandidate.
add_executable(drn_bench_planning bench_planning.cpp)
target_link_libraries(drn_bench_planning PRIVATE benchmark::benchmark drn::planning drn_options)
