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

# The programs that run inside the guest. Built here from the sources with a portable -march
# (the tree may be built with -march=native, whose AVX2/FMA code QEMU's TCG does not run), and
# without tandem_app so that they do not pull in the estimator and the simulator.
file(GLOB _hil_lib_src CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/hal/canopen/*.cpp
     ${PROJECT_SOURCE_DIR}/hal/socketcan/*.cpp)
add_library(tandem_hil_guest STATIC ${_hil_lib_src} ${PROJECT_SOURCE_DIR}/app/posix_clock.cpp)
target_include_directories(tandem_hil_guest PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(tandem_hil_guest PRIVATE -march=x86-64 -mtune=generic)
function(tandem_hil_guest_exe name src)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tandem_hil_guest)
  target_compile_options(${name} PRIVATE -march=x86-64 -mtune=generic)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/hil/bin)
endfunction()
tandem_hil_guest_exe(tandem-drive-sim-guest ${PROJECT_SOURCE_DIR}/app/main_tandem_drive_sim.cpp)
tandem_hil_guest_exe(tandem-hil-master ${CMAKE_CURRENT_SOURCE_DIR}/hil_master.cpp)
tandem_hil_guest_exe(tandem-candump-check ${CMAKE_CURRENT_SOURCE_DIR}/candump_check.cpp)
set(TANDEM_HIL_TARGETS tandem-drive-sim-guest tandem-hil-master tandem-candump-check)

add_test(NAME hil_vcan
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_hil.sh --bin ${CMAKE_BINARY_DIR}/hil/bin
                 --work ${CMAKE_BINARY_DIR}/hil/work)
set_tests_properties(hil_vcan PROPERTIES LABELS "hil" TIMEOUT 300 SKIP_RETURN_CODE 77)
