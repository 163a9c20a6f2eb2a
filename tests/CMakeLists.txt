# One test binary per module folder; every *_test.cpp in it is compiled in.
function(hrad_module_tests name dir)
  file(GLOB _t CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(_t)
    hrad_gtest(${name} SOURCES ${_t} LIBS ${ARGN})
  endif()
endfunction()

hrad_module_tests(util_tests util hrad_util hrad_geometry)
hrad_module_tests(scene_tests scene hrad_scene)
hrad_module_tests(visibility_tests visibility hrad_visibility)
hrad_module_tests(transport_tests transport hrad_transport)
hrad_module_tests(cli_tests cli hrad_scene)
