set(ECOMPASS_VECTORS ${CMAKE_CURRENT_SOURCE_DIR}/../vectors)
foreach(t test_mathf test_sim test_sensor test_motion test_compat test_vectors test_compass test_magcal test_hal test_harness test_aided test_aided_verdict test_aided_static test_accelcal test_aided_jacobian test_aided_job test_online test_motioncal)
  add_executable(${t} ${t}.c)
  target_link_libraries(${t} PRIVATE ecompass)
  target_compile_options(${t} PRIVATE -Wall -Wextra ${ECOMPASS_WERROR_FLAG})
  add_test(NAME ${t} COMMAND ${t} ${ECOMPASS_VECTORS})
endforeach()
# the Jacobian check is internal to the library
target_include_directories(test_aided_jacobian PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../c/src)
target_include_directories(test_aided_job PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../c/src)
# and so are the scalar eCompass's shortcuts
target_include_directories(test_mathf PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../c/src)
# and the 10-element fit's two quadric scales
target_include_directories(test_magcal PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../../c/src)
