# The C core (static library `ecompass`), its tests and examples.
# pip never needs this file: setup.py compiles the same c/src/*.c sources.
cmake_minimum_required(VERSION 3.21) # PROJECT_IS_TOP_LEVEL
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/VERSION ECOMPASS_VERSION LIMIT_COUNT 1)
project(ecompass VERSION ${ECOMPASS_VERSION} LANGUAGES C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
# Without a build type: Release on a host; on bare metal (the Generic system of
# cmake/arm-none-eabi.cmake) MinSizeRel, since Release's -O3 comes after the
# toolchain's -Os on the command line and about doubles the code.
if(NOT CMAKE_BUILD_TYPE)
  if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
    set(CMAKE_BUILD_TYPE MinSizeRel)
  else()
    set(CMAKE_BUILD_TYPE Release)
  endif()
endif()

option(ECOMPASS_TESTS "Build the C tests" ${PROJECT_IS_TOP_LEVEL})
option(ECOMPASS_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# Warnings as errors for the project's own builds (make test turns it on). Off
# by default: a consumer's newer or different compiler may add a warning, and
# that must not stop their build.
option(ECOMPASS_WERROR "Treat the C core's (and its tests') warnings as errors" OFF)
set(ECOMPASS_WERROR_FLAG "")
if(ECOMPASS_WERROR)
  set(ECOMPASS_WERROR_FLAG -Werror)
endif()

# Strict warnings for the core (GCC, clang and MinGW spellings); -fno-math-errno
# lets sqrtf be one instruction, -fno-trapping-math lets GCC if-convert (and so
# vectorise) float selects, -ffp-contract=off keeps results identical across
# targets and to the Python extension (setup.py uses the same flags).
set(ECOMPASS_WARNINGS -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion
    -Wundef ${ECOMPASS_WERROR_FLAG})
set(ECOMPASS_FP_FLAGS -fno-math-errno -fno-trapping-math -ffp-contract=off)

file(GLOB ECOMPASS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/c/src/*.c)
add_library(ecompass STATIC ${ECOMPASS_SOURCES})
target_include_directories(ecompass PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/c/include>
                                           $<INSTALL_INTERFACE:include>)
target_compile_options(ecompass PRIVATE ${ECOMPASS_WARNINGS} ${ECOMPASS_FP_FLAGS})
if(NOT CMAKE_CROSSCOMPILING)
  target_compile_options(ecompass PRIVATE -O3)
  find_library(M_LIB m)
  if(M_LIB)
    target_link_libraries(ecompass PUBLIC ${M_LIB})
  endif()
endif()

# float-cast-overflow is not part of -fsanitize=undefined (GCC, clang): a NaN
# or out-of-range float converted to an integer is undefined behaviour that
# UBSan otherwise never reports.
set(ECOMPASS_SANITIZERS address,undefined,float-cast-overflow)
if(ECOMPASS_SANITIZE)
  add_compile_options(-fsanitize=${ECOMPASS_SANITIZERS} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ECOMPASS_SANITIZERS})
  target_compile_options(ecompass PRIVATE -fsanitize=${ECOMPASS_SANITIZERS}
                         -fno-sanitize-recover=all -fno-omit-frame-pointer)
endif()

if(ECOMPASS_TESTS AND NOT CMAKE_CROSSCOMPILING)
  enable_testing()
  add_subdirectory(tests/c)
  add_subdirectory(examples/c)
  add_subdirectory(bench/c)
endif()

# The host-free C tests and the harness on an emulated Cortex-M4F
# (cross build only; make test-m4f).
option(ECOMPASS_M4F_TESTS "Cross build: run the C tests on Cortex-M4F under QEMU" OFF)
if(ECOMPASS_M4F_TESTS AND CMAKE_CROSSCOMPILING)
  enable_testing()
  add_subdirectory(cmake/m4f)
endif()

# cmake --install (headers, library, ecompass::ecompass config,
# pkg-config) and the ecompass::ecompass alias for add_subdirectory/FetchContent.
include(cmake/install.cmake)
