# The parts database (docs/db.md): SQLite through its C API.
find_package(SQLite3 REQUIRED GLOBAL)
add_library(multiscope_db
  sqlite.cpp
  schema.cpp
  parts_db.cpp
  teach_part.cpp
)
add_library(multiscope::db ALIAS multiscope_db)
target_link_libraries(multiscope_db PUBLIC multiscope::track multiscope::geometry PRIVATE SQLite::SQLite3 opencv_imgcodecs)
