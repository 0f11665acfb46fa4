# Nodes and bars as structure of arrays, slab colouring, node-set selection.  A bar's state is its
# law's (constitutive/rocha_bilinear.hpp).
file(GLOB LDEM_NETWORK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_network STATIC ${LDEM_NETWORK_SOURCES})
target_link_libraries(ldem_network PUBLIC ldem_constitutive PRIVATE OpenMP::OpenMP_CXX ldem_warnings)
