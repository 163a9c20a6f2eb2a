hrad_module(hrad_visibility hrad_scene hrad_util embree)
