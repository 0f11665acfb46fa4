# Fracture post-processing shared by every front end: fractured area, crack path, branching,
# fragments and crack speed from a plain description of nodes and bars (fracture_input.hpp).
# Depends on nothing else of ldem.
file(GLOB LDEM_FRACTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_fracture STATIC ${LDEM_FRACTURE_SOURCES})
target_link_libraries(ldem_fracture PUBLIC nlohmann_json::nlohmann_json PRIVATE ldem_warnings)
