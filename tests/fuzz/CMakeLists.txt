# libFuzzer targets (clang only): CANopen decoders + error-frame mapping, model-file loader,
# config loader. The code under test is compiled here again with coverage + ASan + UBSan
# (fuzzer-no-link) so that the rest of the tree keeps its normal flags. Short runs are ctests
# (label fuzz); tests/fuzz/run_fuzz.sh does the long runs (docs/fuzzing.md).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TANDEM_WITH_FUZZ needs clang (cmake --preset fuzz), got ${CMAKE_CXX_COMPILER_ID}")
endif()
set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
set(_src ${PROJECT_SOURCE_DIR})
file(GLOB _fuzz_lib_src CONFIGURE_DEPENDS ${_src}/control/*.cpp ${_src}/model/*.cpp)
# Only the estimator files the loaders (and control's state estimator) need.
list(APPEND _fuzz_lib_src ${_src}/estimator/model_file.cpp ${_src}/estimator/quant.cpp
     ${_src}/estimator/reference_model.cpp ${_src}/estimator/causal_filter.cpp)
# The config loader validates the CANopen settings (bus load) with the master's own mapping.
list(APPEND _fuzz_lib_src ${_src}/hal/canopen/cia301.cpp ${_src}/hal/canopen/cia402.cpp
     ${_src}/hal/canopen/bus_load.cpp ${_src}/hal/canopen/joint_drive.cpp
     ${_src}/hal/socketcan/error_frame.cpp ${_src}/app/config.cpp ${_src}/app/backend_registry.cpp ${_src}/app/arm_config.cpp
     ${_src}/app/config_reader.cpp ${_src}/app/canopen_config.cpp)
add_library(tandem_fuzz_under_test STATIC ${_fuzz_lib_src})
target_include_directories(tandem_fuzz_under_test PUBLIC ${_src})
# -Wno-error: other modules' clang-only warnings (reported to their owners) must not stop the
# fuzzers; the tree's own clang build still has -Werror.
target_compile_options(tandem_fuzz_under_test PUBLIC ${_san} PRIVATE -fsanitize=fuzzer-no-link -Wno-error)
target_link_libraries(tandem_fuzz_under_test PUBLIC Eigen3::Eigen yaml-cpp)
target_link_options(tandem_fuzz_under_test PUBLIC ${_san})

# Seeds that are binary and derived from code (the reference model file).
add_executable(tandem-fuzz-seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.cpp)
target_link_libraries(tandem-fuzz-seeds PRIVATE tandem_fuzz_under_test)
set_target_properties(tandem-fuzz-seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/bin)

set(TANDEM_FUZZ_RUNS 20000 CACHE STRING "executions per fuzz target in the ctest short run")
file(GLOB _fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(_f ${_fuzzers})
  get_filename_component(_n ${_f} NAME_WE)
  string(REPLACE "fuzz_" "" _what ${_n})
  add_executable(${_n} ${_f})
  target_link_libraries(${_n} PRIVATE tandem_fuzz_under_test)
  target_compile_options(${_n} PRIVATE -fsanitize=fuzzer)
  target_link_options(${_n} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${_n} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz/bin)
  add_test(NAME fuzz_${_what}_short
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh --bin ${CMAKE_BINARY_DIR}/fuzz/bin
                   --target ${_what} --runs ${TANDEM_FUZZ_RUNS} --work ${CMAKE_BINARY_DIR}/fuzz/work)
  set_tests_properties(fuzz_${_what}_short PROPERTIES LABELS "fuzz" TIMEOUT 300)
endforeach()
