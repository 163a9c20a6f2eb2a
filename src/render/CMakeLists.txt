hrad_module(hrad_render hrad_visibility hrad_scene hrad_geometry hrad_util)
target_include_directories(hrad_render SYSTEM PRIVATE /usr/include/stb)
