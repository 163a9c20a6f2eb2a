hrad_module(hrad_geometry glm::glm)
