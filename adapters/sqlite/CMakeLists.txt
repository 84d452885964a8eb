# The SQLite trial store. SQLite stays private: nothing outside src/ sees sqlite3.h.
find_package(SQLite3 REQUIRED)
add_library(boptgmm_adapter_sqlite
  src/codec.cc
  src/connection.cc
  src/file_header.cc
  src/open_database.cc
  src/records.cc
  src/row_reader.cc
  src/run_lock_file.cc
  src/schema.cc
  src/sqlite_trial_store.cc
  src/uri.cc
)
add_library(boptgmm::adapter_sqlite ALIAS boptgmm_adapter_sqlite)
target_include_directories(boptgmm_adapter_sqlite PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(boptgmm_adapter_sqlite PUBLIC boptgmm::application PRIVATE SQLite::SQLite3)
boptgmm_layer_options(boptgmm_adapter_sqlite)
