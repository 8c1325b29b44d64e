# Cross build for the robot computer (aarch64) with Debian's g++-aarch64-linux-gnu.
# Target libraries come from Debian multiarch (libgtest-dev:arm64, libyaml-cpp-dev:arm64);
# Eigen is header-only and shared with the host.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
# The interpreter comes from the -L prefix (libc6-arm64-cross), but without LD_LIBRARY_PATH the
# dynamic loader finds libc.so.6 through the host's ld.so.cache in /lib/aarch64-linux-gnu, i.e.
# libc6:arm64 pulled in by libgtest-dev:arm64. The two are different Debian builds of glibc 2.36;
# mixing a loader of one with the libc of the other hangs pthread_create forever (measured: every
# test that starts a thread timed out in CI). Pinning libc to the prefix keeps loader and libc one
# build; gtest and yaml-cpp still come from multiarch.
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L /usr/aarch64-linux-gnu
    -E LD_LIBRARY_PATH=/usr/aarch64-linux-gnu/lib)
# Programs (code generators) come from the host; libraries and packages only from the target.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
