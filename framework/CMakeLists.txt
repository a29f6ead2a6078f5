# The nmkit library: every piece the tools, demos and tests compose. No main() here.
file(GLOB_RECURSE NMKIT_FRAMEWORK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# The OpenImageIO back end is a module of its own, loaded on first use (io/image_backend.h).
list(REMOVE_ITEM NMKIT_FRAMEWORK_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/io/image_oiio.cpp)
add_library(nmkit_image_oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/image_oiio.cpp)
target_include_directories(nmkit_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(nmkit_image_oiio PRIVATE OpenImageIO::OpenImageIO)
set_target_properties(nmkit_image_oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

add_library(nmkit_framework STATIC ${NMKIT_FRAMEWORK_SOURCES})
add_dependencies(nmkit_framework nmkit_image_oiio)
target_include_directories(nmkit_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nmkit_framework PUBLIC
  GLM_FORCE_XYZW_ONLY
  NMKIT_EFFECTS_DIR="${NMKIT_EFFECTS_DIR}")
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/io/image.cpp PROPERTIES COMPILE_DEFINITIONS
  "NMKIT_IMAGE_PLUGIN_PATH=\"$<TARGET_FILE:nmkit_image_oiio>\";NMKIT_IMAGE_PLUGIN_NAME=\"$<TARGET_FILE_NAME:nmkit_image_oiio>\"")
# glfw and OSMesa only, never libGL: GL entry points come through one loader table (STACK.md pitfall 3).
# OpenImageIO only through the module above; libpng for plain PNGs (io/image.cpp).
target_link_libraries(nmkit_framework PUBLIC
  glm::glm embree meshoptimizer::meshoptimizer TinyGLTF::TinyGLTF TBB::tbb Eigen3::Eigen Threads::Threads fmt::fmt
  glfw PkgConfig::OSMESA PNG::PNG ${CMAKE_DL_LIBS})
