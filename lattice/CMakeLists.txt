# The cubic-module front end: lattice geometry -> network.
file(GLOB LDEM_LATTICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_lattice STATIC ${LDEM_LATTICE_SOURCES})
target_link_libraries(ldem_lattice PUBLIC ldem_network PRIVATE OpenMP::OpenMP_CXX ldem_warnings)
