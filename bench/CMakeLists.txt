add_executable(multiscope_bench bench_match.cpp)
target_link_libraries(multiscope_bench PRIVATE multiscope::core benchmark::benchmark ${OpenCV_LIBS})
