# The `ldem` command line.  The default case is embedded at build time.
file(READ ${PROJECT_SOURCE_DIR}/cases/05_notched_plate/case.toml LDEM_DEFAULT_CASE_TEXT)
configure_file(default_case.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_case.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${PROJECT_SOURCE_DIR}/cases/05_notched_plate/case.toml)
file(GLOB LDEM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(ldem ${LDEM_APP_SOURCES})
target_include_directories(ldem PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_compile_definitions(ldem PRIVATE LDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(ldem PRIVATE ldem_driver OpenMP::OpenMP_CXX CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
                      ldem_warnings)
