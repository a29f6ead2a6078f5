file(GLOB NMKIT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nmkit/*.cpp)
add_executable(nmkit ${NMKIT_CLI_SOURCES})
target_link_libraries(nmkit PRIVATE nmkit_framework)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/normalmapper/main.cpp)
  add_executable(normalmapper ${CMAKE_CURRENT_SOURCE_DIR}/normalmapper/main.cpp)
  target_link_libraries(normalmapper PRIVATE nmkit_framework)
endif()
