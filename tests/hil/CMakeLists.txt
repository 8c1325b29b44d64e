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

# The guest runs the firmware's own binaries, tandem-sim (config/vcan.yaml: the socketcan backend
# with simulated arms), tandem (production, arms on CAN: arms_can) and tandem-drive-sim from
# ${CMAKE_BINARY_DIR}/bin, next to an independent candump decoder. They must be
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
# Alone: under TCG the guest's two vCPUs are the host's two cores. 23 scenarios, ~6 min on this
# host (the guest's own limit is 900 s, run_hil.sh).
set_tests_properties(hil_vcan PROPERTIES LABELS "hil" TIMEOUT 1000 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)

# An independent CANopen peer (issue 12 item 4, tests/hil/npm_peer/run_npm_peer.sh): the
# firmware's master against drives made of the `canopen` npm package (npm_peer_fw_master), and
# tandem-drive-sim against a master made of it (npm_peer_js_master), in the QEMU guest. The
# packages (versions pinned by tests/hil/npm_peer/package-lock.json) are installed by the fixture
# npm_peer_install into ${CMAKE_BINARY_DIR}/npm_peer; if that fails the tests that need it are
# not run and ctest counts them as failed. npm_peer_check needs only node (labelled hil too, so
# that runs without the HIL dependencies, ctest -LE hil, do not need node).
set(_npm_peer ${CMAKE_CURRENT_SOURCE_DIR}/npm_peer)
set(_npm_dir ${CMAKE_BINARY_DIR}/npm_peer)
add_test(NAME npm_peer_check COMMAND ${_npm_peer}/run_npm_peer.sh check)
set_tests_properties(npm_peer_check PROPERTIES LABELS "hil;npm_peer" TIMEOUT 60)
add_test(NAME npm_peer_install COMMAND ${_npm_peer}/run_npm_peer.sh install --npm-dir ${_npm_dir})
set_tests_properties(npm_peer_install PROPERTIES LABELS "hil;npm_peer" TIMEOUT 300
                     FIXTURES_SETUP npm_peer)
add_test(NAME npm_peer_host COMMAND node --test ${_npm_peer}/test_js_peer.js)
set_tests_properties(npm_peer_host PROPERTIES LABELS "hil;npm_peer" TIMEOUT 60
                     FIXTURES_REQUIRED npm_peer ENVIRONMENT "NODE_PATH=${_npm_dir}/node_modules")
add_test(NAME npm_peer_fw_master
         COMMAND ${_npm_peer}/run_npm_peer.sh fw_master --bin ${CMAKE_BINARY_DIR}/bin
                 --npm-dir ${_npm_dir} --work ${CMAKE_BINARY_DIR}/hil/npm_peer_fw)
add_test(NAME npm_peer_js_master
         COMMAND ${_npm_peer}/run_npm_peer.sh js_master --bin ${CMAKE_BINARY_DIR}/bin
                 --npm-dir ${_npm_dir} --work ${CMAKE_BINARY_DIR}/hil/npm_peer_js
                 --js-args --require-mapping)
# One QEMU guest at a time: two TCG guests on the 2-core hosts slow each other past the
# timing tolerances (the JavaScript peer is slow enough already).
set_tests_properties(npm_peer_fw_master npm_peer_js_master PROPERTIES LABELS "hil;npm_peer"
                     TIMEOUT 400 SKIP_RETURN_CODE 77 FIXTURES_REQUIRED npm_peer
                     RESOURCE_LOCK qemu_guest)
# The JavaScript peer under TCG keeps up with the 200 Hz SYNC only partly; a test running on the
# other core at the same time starved it into stale TPDOs (seen once, host load 4): the two
# guest tests with it run alone.
set_tests_properties(npm_peer_fw_master npm_peer_js_master PROPERTIES RUN_SERIAL TRUE)
set_tests_properties(hil_vcan PROPERTIES RESOURCE_LOCK qemu_guest)
