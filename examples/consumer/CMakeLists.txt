# A firmware project consuming ecompass, three ways:
#   cmake -S . -B b -DCMAKE_PREFIX_PATH=/ecompass/prefix      (installed package)
#   cmake -S . -B b -DECOMPASS_SOURCE_DIR=/path/to/ecompass    (add_subdirectory)
#   cmake -S . -B b -DECOMPASS_SOURCE_DIR=... -DECOMPASS_FETCHCONTENT=ON
# For Cortex-M4F add -DCMAKE_TOOLCHAIN_FILE=<ecompass>/cmake/arm-none-eabi.cmake.
cmake_minimum_required(VERSION 3.21)
project(ecompass_consumer C)

option(ECOMPASS_FETCHCONTENT "Use FetchContent on ECOMPASS_SOURCE_DIR" OFF)
if(ECOMPASS_SOURCE_DIR AND ECOMPASS_FETCHCONTENT)
  include(FetchContent)
  FetchContent_Declare(ecompass SOURCE_DIR ${ECOMPASS_SOURCE_DIR})
  FetchContent_MakeAvailable(ecompass)
elseif(ECOMPASS_SOURCE_DIR)
  add_subdirectory(${ECOMPASS_SOURCE_DIR} ecompass)
else()
  find_package(ecompass 0.2 CONFIG REQUIRED)
endif()
message(STATUS "ecompass ${ecompass_VERSION}")

add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE ecompass::ecompass)
set_target_properties(consumer PROPERTIES C_STANDARD 99)
target_compile_options(consumer PRIVATE -Wall -Wextra -Werror)
if(CMAKE_CROSSCOMPILING)
  set_target_properties(consumer PROPERTIES SUFFIX .elf)
  target_compile_definitions(consumer PRIVATE CONSUMER_QUIET)
endif()
