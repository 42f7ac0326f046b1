# Google Benchmark suites; read them on Release builds only, as ratios to BM_BareFftw.
find_package(benchmark REQUIRED)
add_executable(drn_bench bench_chain.cpp)
target_link_libraries(drn_bench PRIVATE benchmark::benchmark PkgConfig::FFTW3F Threads::Threads drn_options)
