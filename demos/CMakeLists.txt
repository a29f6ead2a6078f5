# One folder per demo, each with a main.cpp on the framework.
file(GLOB NMKIT_DEMO_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${NMKIT_DEMO_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/main.cpp)
    get_filename_component(name ${dir} NAME)
    add_executable(demo-${name} ${dir}/main.cpp)
    target_link_libraries(demo-${name} PRIVATE nmkit_framework)
  endif()
endforeach()
