add_executable(simulate_demo simulate_demo.c)
target_link_libraries(simulate_demo PRIVATE ecompass)
target_compile_options(simulate_demo PRIVATE -Wall -Wextra -Werror)
add_test(NAME example_simulate_demo COMMAND simulate_demo 5 1)
