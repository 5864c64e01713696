# record: the station's streams to a directory (OME-TIFF per camera through
# libtiff, events.jsonl, rig.json) and a recording replayed as a frame source.
find_package(TIFF REQUIRED)
find_package(Threads REQUIRED)
add_library(multiscope_record ome_xml.cpp tiff_io.cpp tiff_layout.cpp ome_tiff_writer.cpp ome_tiff_reader.cpp
  replay_source.cpp event_log.cpp track_json.cpp recorder.cpp)
add_library(multiscope::record ALIAS multiscope_record)
target_link_libraries(multiscope_record PUBLIC multiscope::camera multiscope::track TIFF::TIFF
  nlohmann_json::nlohmann_json Threads::Threads)
