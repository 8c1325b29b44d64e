# Hardware-in-loop on vcan inside QEMU (the host kernel has no CAN), plus the SocketCAN unit
# tests that run on any host.

# Host unit tests of hal/socketcan (error-frame mapping, clean open() failure). Registered here
# unless tests/CMakeLists.txt already has tandem_test_folder(socketcan tandem_app).
file(GLOB _sc_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/../socketcan/test_*.cpp)
foreach(_t ${_sc_tests})
  get_filename_component(_n ${_t} NAME_WE)
  set(_exe socketcan_${_n})
  if(NOT TARGET ${_exe})
    add_executable(${_exe} ${_t})
    target_link_libraries(${_exe} PRIVATE tandem_app GTest::gtest GTest::gtest_main)
    target_include_directories(${_exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
    set_target_properties(${_exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)
    add_test(NAME ${_exe} COMMAND ${_exe} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${_exe} PROPERTIES LABELS "socketcan" TIMEOUT 60)
  endif()
endforeach()

# The guest runs the firmware's own binaries, tandem and tandem-drive-sim from ${CMAKE_BINARY_DIR}/bin
# (tandem run --config config/vcan.yaml), next to an independent candump decoder. They must be
# built without TANDEM_NATIVE_ARCH (the release preset is portable): host-specific instructions
# such as AVX-512 are not guaranteed to run under QEMU's TCG, and the test skips (77) if they are.
add_executable(tandem-candump-check ${CMAKE_CURRENT_SOURCE_DIR}/candump_check.cpp)
set_target_properties(tandem-candump-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
add_executable(tandem-can-storm ${CMAKE_CURRENT_SOURCE_DIR}/can_storm.cpp)
set_target_properties(tandem-can-storm PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(_hil_native "")
if(TANDEM_NATIVE_ARCH)
  set(_hil_native --native-arch)
endif()
add_test(NAME hil_vcan
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_hil.sh --bin ${CMAKE_BINARY_DIR}/bin
                 --config ${PROJECT_SOURCE_DIR}/config/vcan.yaml --work ${CMAKE_BINARY_DIR}/hil/work
                 ${_hil_native})
set_tests_properties(hil_vcan PROPERTIES LABELS "hil" TIMEOUT 600 SKIP_RETURN_CODE 77)
