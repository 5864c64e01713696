# Noise exclusion. FFTW3 (single precision) for the notch transforms, and
# opencv_contrib's ximgproc for thinning (libfftw3-dev, libopencv-contrib-dev).
add_library(multiscope_filter
  args.cpp
  binarize.cpp
  convolve.cpp
  edges.cpp
  fft.cpp
  histogram.cpp
  levels.cpp
  morphology.cpp
  notch.cpp
  peak_spread.cpp
  peaks.cpp
  pipeline.cpp
  rank.cpp
  spectrum.cpp
  steps.cpp
)
add_library(multiscope::filter ALIAS multiscope_filter)
target_link_libraries(multiscope_filter PUBLIC multiscope::image opencv_core
  PRIVATE opencv_imgproc opencv_ximgproc PkgConfig::FFTW3F)
# peak_spread's demodulation loops: OpenMP's simd pragma (vectorisation only, no threads).
# clang at -O1 (the fuzz build) may not vectorise and says so as a warning,
# which -Werror would make fatal: the loop is right either way.
target_compile_options(multiscope_filter PRIVATE -fopenmp-simd $<$<CXX_COMPILER_ID:Clang>:-Wno-pass-failed>)
