# Offline tools. tandem_data: trial CSV I/O, manifest, preprocessing, dataset split — shared by
# synth, train and eval. The libtorch trainer is optional so the firmware never needs libtorch.
file(GLOB _data_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/data/*.cpp)
if(_data_src)
  add_library(tandem_data STATIC ${_data_src})
else()
  add_library(tandem_data INTERFACE)
endif()
target_include_directories(tandem_data INTERFACE ${PROJECT_SOURCE_DIR})
if(_data_src)
  target_include_directories(tandem_data PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(tandem_data PUBLIC tandem_sim tandem_control tandem_estimator)
else()
  target_link_libraries(tandem_data INTERFACE tandem_sim tandem_control tandem_estimator)
endif()

set(TANDEM_HAVE_TORCH OFF PARENT_SCOPE)
set(_have_torch OFF)
if(TANDEM_WITH_TORCH AND NOT CMAKE_CROSSCOMPILING)
  # GLOBAL: the imported torch targets must be visible from tests/ too (tests/train links
  # tandem_train, whose interface names them).
  find_package(Torch QUIET GLOBAL)
  file(GLOB _train_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/train/*.cpp)
  if(Torch_FOUND AND _train_src)
    add_library(tandem_train STATIC ${_train_src})
    target_link_libraries(tandem_train PUBLIC tandem_data ${TORCH_LIBRARIES})
    # libtorch's headers do not survive our warning set; they are not our code.
    target_compile_options(tandem_train PRIVATE -Wno-error -w)
    target_include_directories(tandem_train SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
    set(_have_torch ON)
  elseif(NOT Torch_FOUND)
    message(STATUS "libtorch not found: tandem-lab is built without 'train'")
  endif()
endif()
set(TANDEM_HAVE_TORCH ${_have_torch} PARENT_SCOPE)

file(GLOB _lab_src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lab/*.cpp)
if(_lab_src)
  add_executable(tandem-lab ${_lab_src})
  # tandem_app_sim: `eval`'s runtime row is built by the firmware's own config loader and
  # factory, for configs of either backend (config/sim.yaml is the usual one).
  target_link_libraries(tandem-lab PRIVATE tandem_data tandem_app_sim)
  if(_have_torch)
    target_link_libraries(tandem-lab PRIVATE tandem_train)
    target_compile_definitions(tandem-lab PRIVATE TANDEM_HAVE_TORCH=1)
  endif()
endif()
