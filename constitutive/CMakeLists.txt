# Bar laws and material fields.  Depends on nothing else of ldem.
file(GLOB LDEM_CONSTITUTIVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ldem_constitutive STATIC ${LDEM_CONSTITUTIVE_SOURCES})
# Headers of ldem name each other by relative path ("../network/network.hpp"), so no library
# exports an include directory; a source that names a header from the repository root
# ("constitutive/rocha_bilinear.hpp") has the root as a PRIVATE include directory.  What a folder
# may include is tests/layering/check_layering.py's to check.
target_include_directories(ldem_constitutive PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(ldem_constitutive PRIVATE ldem_warnings)
