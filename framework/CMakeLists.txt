# The nmkit library: every piece the tools, demos and tests compose. No main() here.
file(GLOB_RECURSE NMKIT_FRAMEWORK_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(nmkit_framework STATIC ${NMKIT_FRAMEWORK_SOURCES})
target_include_directories(nmkit_framework PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(nmkit_framework PUBLIC
  GLM_FORCE_XYZW_ONLY
  NMKIT_EFFECTS_DIR="${NMKIT_EFFECTS_DIR}")
# glfw and OSMesa only, never libGL: GL entry points come through one loader table (STACK.md pitfall 3).
target_link_libraries(nmkit_framework PUBLIC
  glm::glm OpenImageIO::OpenImageIO embree meshoptimizer::meshoptimizer TinyGLTF::TinyGLTF TBB::tbb Eigen3::Eigen Threads::Threads fmt::fmt
  glfw PkgConfig::OSMESA)
