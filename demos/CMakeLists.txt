# What the demos share (common/: the bunny scene, its cached in-process bakes, the split-screen runner),
# then one folder per demo, each with a main.cpp on the framework.
add_library(nmkit_demo_common STATIC ${CMAKE_CURRENT_SOURCE_DIR}/common/demo_scenes.cpp)
target_include_directories(nmkit_demo_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(nmkit_demo_common PUBLIC nmkit_app nmkit_jobs)

file(GLOB NMKIT_DEMO_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${NMKIT_DEMO_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/main.cpp)
    get_filename_component(name ${dir} NAME)
    add_executable(demo-${name} ${dir}/main.cpp)
    target_link_libraries(demo-${name} PRIVATE nmkit_demo_common)
    target_compile_definitions(demo-${name} PRIVATE NMKIT_SHARED_DATA="${NMKIT_SHARED_DATA}")
  endif()
endforeach()
