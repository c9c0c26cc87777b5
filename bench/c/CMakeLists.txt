add_executable(bench_sim bench_sim.c)
target_link_libraries(bench_sim PRIVATE ecompass)
target_compile_options(bench_sim PRIVATE -O2)
