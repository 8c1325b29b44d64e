cmake_minimum_required(VERSION 3.25)
project(tandem VERSION 0.1.0 LANGUAGES C CXX)

# Why these options: the firmware (app, hal, control, estimator) must build for the robot
# computer without libtorch or the host's CAN-less kernel getting in the way; the trainer and
# the hardware-in-loop harness are host-only extras.
option(TANDEM_WITH_TORCH "Build the libtorch trainer (tandem-lab train)" ON)
option(TANDEM_WITH_BENCH "Build the Google Benchmark binary" ON)
# The release preset targets x86-64-v3 (AVX2 + FMA, the CI machines' and QEMU TCG's level) so
# its binaries run on any such host and in the HIL guest; TANDEM_NATIVE_ARCH adds the build
# machine's own extensions (AVX-512 on some hosts, which TCG does not run): benchmarks only.
set(TANDEM_ARCH "" CACHE STRING "x86 -march level, e.g. x86-64-v3; empty = the compiler's default")
option(TANDEM_NATIVE_ARCH "Compile for the build machine's CPU (-march=native, not portable; no HIL)" OFF)
option(TANDEM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TANDEM_WITH_HIL "Register the QEMU + vcan hardware-in-loop tests" ON)
option(TANDEM_WITH_FUZZ "Build libFuzzer targets (needs clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wpedantic -Werror -Wshadow -Wnon-virtual-dtor
                    -Wold-style-cast -Wcast-align -Wnull-dereference -Wdouble-promotion
                    -Wimplicit-fallthrough)
if(TANDEM_NATIVE_ARCH AND NOT CMAKE_CROSSCOMPILING)
  add_compile_options(-march=native)
elseif(TANDEM_ARCH AND NOT CMAKE_CROSSCOMPILING)
  # CI machines differ (some have AVX-512, one had less): a level this CPU cannot run would make
  # every test die with SIGILL, so check it here and fall back loudly to the compiler's default.
  include(CheckCXXSourceRuns)
  set(CMAKE_REQUIRED_FLAGS -march=${TANDEM_ARCH})
  check_cxx_source_runs("int main() { __builtin_cpu_init(); return __builtin_cpu_supports(\"${TANDEM_ARCH}\") ? 0 : 1; }"
                        TANDEM_ARCH_RUNS_HERE)
  unset(CMAKE_REQUIRED_FLAGS)
  if(TANDEM_ARCH_RUNS_HERE)
    add_compile_options(-march=${TANDEM_ARCH})
  else()
    message(WARNING "TANDEM_ARCH=${TANDEM_ARCH}: this CPU (or compiler) cannot run it; building "
                    "for the compiler's default x86-64 instead (correct, slower MLP)")
  endif()
endif()
if(TANDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(yaml-cpp QUIET)
if(NOT yaml-cpp_FOUND AND CMAKE_CROSSCOMPILING)
  # Debian's libyaml-cpp-dev is not co-installable across architectures (installing the arm64
  # one removes the host's), so a cross build links the target's runtime library
  # (libyaml-cpp0.7:arm64) against the host's headers, which are architecture-independent.
  find_library(TANDEM_YAML_LIBRARY NAMES yaml-cpp libyaml-cpp.so.0.7 REQUIRED)
  find_path(TANDEM_YAML_INCLUDE yaml-cpp/yaml.h REQUIRED)
  add_library(yaml-cpp UNKNOWN IMPORTED)
  set_target_properties(yaml-cpp PROPERTIES IMPORTED_LOCATION ${TANDEM_YAML_LIBRARY}
                                            INTERFACE_INCLUDE_DIRECTORIES ${TANDEM_YAML_INCLUDE})
elseif(NOT yaml-cpp_FOUND)
  message(FATAL_ERROR "yaml-cpp not found: run tools/deps.sh base (Debian libyaml-cpp-dev)")
endif()

enable_testing()

# One static library per module folder. Sources are globbed so that each module owns its
# folder without editing shared build files.
function(tandem_module name dir)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(FILTER _src EXCLUDE REGEX ".*/main_[^/]*\\.cpp$")
  if(_src)
    add_library(${name} STATIC ${_src})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  else()
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
  endif()
endfunction()

function(tandem_link name)
  get_target_property(_type ${name} TYPE)
  if(_type STREQUAL "INTERFACE_LIBRARY")
    target_link_libraries(${name} INTERFACE ${ARGN})
  else()
    target_link_libraries(${name} PUBLIC ${ARGN})
  endif()
endfunction()

tandem_module(tandem_hal hal)
tandem_module(tandem_estimator estimator)
tandem_link(tandem_estimator Eigen3::Eigen)
# The robot as a description (kinematics, limits, mecanum geometry): under both the controller
# and the simulator, so neither reaches into the other for it.
tandem_module(tandem_model model)
tandem_link(tandem_model Eigen3::Eigen)
tandem_module(tandem_control control)
tandem_link(tandem_control tandem_model tandem_estimator Eigen3::Eigen)
tandem_module(tandem_canopen hal/canopen)
tandem_link(tandem_canopen tandem_hal)
tandem_module(tandem_sim hal/sim)
tandem_link(tandem_sim tandem_hal tandem_canopen tandem_model tandem_estimator)
tandem_module(tandem_socketcan hal/socketcan)
tandem_link(tandem_socketcan tandem_hal)
tandem_module(tandem_ctl_socket hal/ctl_socket)
tandem_link(tandem_ctl_socket tandem_hal Threads::Threads)
tandem_module(tandem_app app)
tandem_link(tandem_app tandem_hal tandem_canopen tandem_socketcan tandem_ctl_socket tandem_control
            tandem_estimator yaml-cpp Threads::Threads)
# The firmware with the simulated robot (tandem-sim) and the simulated drives' process
# (tandem-drive-sim): app/sim. tools/data's trial reader is for `--leader-trial`.
tandem_module(tandem_app_sim app/sim)
tandem_link(tandem_app_sim tandem_app tandem_sim tandem_data)

# The firmware process and the offline lab; each folder's main_*.cpp becomes one executable.
function(tandem_executables dir)
  file(GLOB _mains CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/main_*.cpp)
  foreach(_m ${_mains})
    get_filename_component(_n ${_m} NAME_WE)
    string(REPLACE "main_" "" _n ${_n})
    string(REPLACE "_" "-" _n ${_n})
    add_executable(${_n} ${_m})
    target_link_libraries(${_n} PRIVATE ${ARGN})
  endforeach()
endfunction()

tandem_executables(app tandem_app)
tandem_executables(app/sim tandem_app_sim)

# The robot computer's Debian package (cpack -G DEB in a build tree; docs/deployment.md): the
# firmware, its service, the robot config and the shipped model. Built for amd64 by the release
# preset and for arm64 by the aarch64 one.
include(GNUInstallDirs)
# cpack installs what is already built (the tests run it after the build): no pass over every
# target of the tree first.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
install(TARGETS tandem RUNTIME DESTINATION bin)
install(FILES config/robot.yaml DESTINATION /etc/tandem)
install(FILES config/models/default.tdm DESTINATION share/tandem/models)
install(FILES config/systemd/tandem.service DESTINATION /lib/systemd/system)
install(FILES config/udev/60-tandem-watchdog.rules DESTINATION /lib/udev/rules.d)
install(FILES docs/deployment.md DESTINATION share/doc/tandem)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME tandem)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "tandem maintainers <maintainers@tandem.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "controller firmware: a mobile manipulator carrying a table with a person")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
else()
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
# Debian 12's versions of what `tandem` links (ldd: libyaml-cpp, libstdc++, libgcc, libc).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libc6 (>= 2.36), libstdc++6 (>= 12), libgcc-s1, libyaml-cpp0.7, adduser")
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_SOURCE_DIR}/config/debian/conffiles
                                       ${PROJECT_SOURCE_DIR}/config/debian/postinst
                                       ${PROJECT_SOURCE_DIR}/config/debian/prerm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)

add_subdirectory(tools)
add_subdirectory(tests)
