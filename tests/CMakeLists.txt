# Every tests/<folder>/test_*.cpp is one GoogleTest executable, labelled with its folder, so a
# module's tests live beside each other and `ctest -L <folder>` runs them.
function(tandem_test_folder folder)
  file(GLOB _tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/test_*.cpp)
  file(GLOB _support CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/support_*.cpp)
  foreach(_t ${_tests})
    get_filename_component(_n ${_t} NAME_WE)
    set(_exe ${folder}_${_n})
    string(REPLACE "/" "_" _exe ${_exe})
    add_executable(${_exe} ${_t} ${_support})
    target_link_libraries(${_exe} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main Threads::Threads)
    target_include_directories(${_exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    set_target_properties(${_exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests/bin)
    add_test(NAME ${_exe} COMMAND ${_exe} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(${_exe} PROPERTIES LABELS "${folder}" TIMEOUT 900)
    if(CMAKE_CROSSCOMPILING_EMULATOR)
      # Under qemu-user float code runs ~400x slower: long loops shorten themselves (they still
      # cover >= 1000 consecutive ticks where a test is about drift).
      list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _emu)
      set_tests_properties(${_exe} PROPERTIES ENVIRONMENT
                           "TANDEM_EMULATED=1;TANDEM_TEST_EMULATOR=${_emu}")
    endif()
  endforeach()
endfunction()

tandem_test_folder(estimator tandem_estimator)
tandem_test_folder(model tandem_model)
# The fk tests run the tandem-lab binary, so it must be built before them.
if(TARGET tandem-lab AND TARGET model_test_kinematics)
  add_dependencies(model_test_kinematics tandem-lab)
endif()
tandem_test_folder(control tandem_control)
tandem_test_folder(hal tandem_hal)
tandem_test_folder(canopen tandem_canopen)
tandem_test_folder(sim tandem_sim)
tandem_test_folder(app tandem_app_sim)
if(CMAKE_CROSSCOMPILING_EMULATOR AND TEST app_test_closed_loop)
  # One closed-loop tick is ~400x slower under qemu-user: the emulated run keeps one follow and
  # one intent task plus determinism; the native and ASan runs cover every task.
  set_property(TEST app_test_closed_loop APPEND PROPERTY ENVIRONMENT
               "GTEST_FILTER=Determinism.*:*forward_follow:*rotate_ccw_intent")
  set_property(TEST app_test_fault_injection APPEND PROPERTY ENVIRONMENT
               "GTEST_FILTER=*DriveFaultEmcy:*NanJointReading:*EstimatorOutputNan")
  # Closed-loop runs behind a recorded leader, and the summary's two intent runs (> 10 min under
  # qemu-user): native and ASan only; the recorded leader's unit cases still run here.
  set_property(TEST app_test_leader_trial APPEND PROPERTY ENVIRONMENT
               "GTEST_FILTER=-LeaderTrial.ClosedLoopFollowsARecordedPath:LeaderTrial.NoAllocationOnTheLoopThreadWhileFollowingARecording")
  set_tests_properties(app_test_summary PROPERTIES DISABLED TRUE)
endif()
tandem_test_folder(data tandem_data)
if(CMAKE_CROSSCOMPILING_EMULATOR)
  # The offline tools run on the host; under qemu-user, streaming a data set through the float
  # and fixed-point networks (eval, import's end-to-end check) takes longer than ctest's timeout.
  # The native and ASan runs cover these cases; the emulated run keeps the rest.
  if(TEST data_test_eval)
    set_property(TEST data_test_eval APPEND PROPERTY ENVIRONMENT "GTEST_FILTER=Eval.TraceStartsAPredictionEverySecond")
  endif()
  if(TEST data_test_import)
    set_property(TEST data_test_import APPEND PROPERTY ENVIRONMENT "GTEST_FILTER=-ImportReal.ImportedRecordingsLoadAndEvaluate")
  endif()
endif()
tandem_test_folder(socketcan tandem_app)
if(TANDEM_HAVE_TORCH)
  tandem_test_folder(train tandem_train)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()
if(TANDEM_WITH_HIL AND NOT CMAKE_CROSSCOMPILING AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/hil/CMakeLists.txt)
  add_subdirectory(hil)
endif()
if(TANDEM_WITH_FUZZ AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

if(TANDEM_WITH_BENCH)
  find_package(benchmark QUIET)
  file(GLOB _bench CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(benchmark_FOUND AND _bench)
    add_executable(tandem-bench ${_bench})
    target_link_libraries(tandem-bench PRIVATE tandem_app tandem_estimator benchmark::benchmark)
    target_include_directories(tandem-bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
endif()

# Dependencies point down only, in the sources and in what the production binary links.
add_test(NAME layering
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layers.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(layering PROPERTIES LABELS "layering" TIMEOUT 60)

# The Debian package of this build tree (tests/package/check_deb.sh): amd64 natively, arm64 from
# the aarch64 cross build (its binary run under the emulator for check-config).
if(CMAKE_CROSSCOMPILING_EMULATOR)
  set(_deb_arch arm64)
else()
  set(_deb_arch amd64)
endif()
add_test(NAME package_deb
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/check_deb.sh ${CMAKE_BINARY_DIR} ${_deb_arch}
                 ${CMAKE_CROSSCOMPILING_EMULATOR})
set_tests_properties(package_deb PROPERTIES LABELS "package" TIMEOUT 600)
