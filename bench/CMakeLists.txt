add_executable(procamsim_bench bench_main.cc)
target_link_libraries(procamsim_bench PRIVATE procamsim_sim benchmark::benchmark)
