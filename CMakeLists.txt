cmake_minimum_required(VERSION 3.25)
project(multiscope VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MULTISCOPE_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(MULTISCOPE_TSAN "Build with ThreadSanitizer" OFF)
option(MULTISCOPE_WERROR "Warnings are errors (the presets, and so CI, turn this on)" OFF)
option(MULTISCOPE_FUZZ "Build the libFuzzer targets (fuzz/; clang, ASan + UBSan)" OFF)
option(MULTISCOPE_BUILD_TESTS "Build the tests" ON)
option(MULTISCOPE_BUILD_BENCH "Build the benchmarks" ON)
option(MULTISCOPE_UNITY_APP "Compile the multiscope command's files in batches (CLI11 is compiled once per batch)" ON)

add_compile_options(-Wall -Wextra -Wshadow -Wnon-virtual-dtor)
if(MULTISCOPE_WERROR)
  add_compile_options(-Werror)
endif()
if(MULTISCOPE_SANITIZE)
  # GCC 12's -Wmaybe-uninitialized misfires on libstdc++'s <regex> under the
  # sanitizers' instrumentation (GCC documents the warning as unreliable there).
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MULTISCOPE_FUZZ)
  # The library gets libFuzzer's coverage hooks without its main(); each
  # target in fuzz/ links the fuzzer itself (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MULTISCOPE_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=thread)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# filter/: FFTW3 (single precision) for the notch transforms, and opencv_contrib's
# ximgproc for thinning (libfftw3-dev, libopencv-contrib-dev).
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
if(NOT TARGET opencv_ximgproc)
  message(FATAL_ERROR "opencv_ximgproc not found: install libopencv-contrib-dev (scripts/install-deps.sh)")
endif()

add_subdirectory(src/multiscope)
add_subdirectory(experiments)
add_subdirectory(apps/multiscope)
add_subdirectory(web)  # the operator page (npm + esbuild), docs/web.md

if(MULTISCOPE_FUZZ)
  add_subdirectory(fuzz)
endif()
if(MULTISCOPE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MULTISCOPE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
