# The library, one target per module (docs/architecture.md has the graph,
# and scripts/check_layers.py holds every include to it). Bottom up:
add_subdirectory(common)    # errors, small text helpers
add_subdirectory(geometry)  # ViewGeometry: pixel <-> stage micrometres, view <-> view
add_subdirectory(image)     # grey conversion, pyramids, synthetic test images
add_subdirectory(filter)    # noise exclusion: steps, the pipeline text, the notch filter
add_subdirectory(match)     # the NCC model and its pyramid search
add_subdirectory(camera)    # frame sources (files, video, V4L2) and a rig's set of cameras
add_subdirectory(stage)     # the stage interface, its travel, the simulated stage
add_subdirectory(sim)       # the microscope simulator (a frame source fed the stage position)
add_subdirectory(track)     # targets across frames and views
add_subdirectory(record)    # recordings: OME-TIFF per camera, events, replay as a frame source
add_subdirectory(control)   # selective field of view
add_subdirectory(focus)     # focus measures, autofocus on the stage's z, depth from focus
add_subdirectory(rig)       # the rig: config, calibration, cameras opened from it (top of the library)
add_subdirectory(db)        # the parts database (SQLite)
add_subdirectory(net)       # messages (protobuf) and ZeroMQ plumbing
add_subdirectory(nodes)     # the vision, stage and operator nodes
add_subdirectory(web)       # the web node: the operator page over HTTP

# The whole library, for the apps, experiments and benchmarks that use most of it.
add_library(multiscope_library INTERFACE)
add_library(multiscope::library ALIAS multiscope_library)
target_link_libraries(multiscope_library INTERFACE multiscope::rig multiscope::record multiscope::control multiscope::focus multiscope::track multiscope::match
  multiscope::filter multiscope::sim multiscope::camera multiscope::stage multiscope::geometry multiscope::image)
