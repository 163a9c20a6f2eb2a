file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
list(FILTER _benches EXCLUDE REGEX ".*/page_codec_bench\\.cpp$")
foreach(src ${_benches})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hrad_warnings hrad_solver hrad_visibility hrad_scene benchmark::benchmark)
endforeach()

# Speed against error of the standard solver on the Cornell box (not Google Benchmark).
add_executable(accuracy_cornell ${CMAKE_CURRENT_SOURCE_DIR}/accuracy_cornell.cpp)
target_link_libraries(accuracy_cornell PRIVATE hrad_warnings hrad_solver hrad_reference hrad_scene)

# Coefficient sums per leaf in the closed furnace (energy-conservation diagnostic).
add_executable(furnace_sums ${CMAKE_CURRENT_SOURCE_DIR}/furnace_sums.cpp)
target_link_libraries(furnace_sums PRIVATE hrad_warnings hrad_solver hrad_scene)

# zstd levels, a dictionary and page sizes on a store's checkpoint pages (doc/storage.md; not Google Benchmark).
add_executable(page_codec_bench ${CMAKE_CURRENT_SOURCE_DIR}/page_codec_bench.cpp)
target_link_libraries(page_codec_bench PRIVATE hrad_warnings hrad_storage)

# Radiosity textures paged against in core, per cap and eviction policy (doc/storage.md; not Google Benchmark).
add_executable(texture_paging ${CMAKE_CURRENT_SOURCE_DIR}/texture_paging.cpp)
target_link_libraries(texture_paging PRIVATE hrad_warnings hrad_solver hrad_visibility hrad_scene hrad_storage)

# Stopping and energy at the defaults in closed bright scenes, both solvers (issue 15; not Google Benchmark).
add_executable(convergence ${CMAKE_CURRENT_SOURCE_DIR}/convergence.cpp)
target_link_libraries(convergence PRIVATE hrad_warnings hrad_solver hrad_scene)

# Coefficient sums against hemisphere coverage per leaf, any scene (issue 15 diagnostic; not Google Benchmark).
add_executable(coefficient_sums ${CMAKE_CURRENT_SOURCE_DIR}/coefficient_sums.cpp)
target_link_libraries(coefficient_sums PRIVATE hrad_warnings hrad_solver hrad_transport hrad_visibility hrad_scene)

# The near-field form factor's accuracy against its cost per quadrature setting (issue 16; not Google Benchmark).
add_executable(quadrature_accuracy ${CMAKE_CURRENT_SOURCE_DIR}/quadrature_accuracy.cpp)
target_link_libraries(quadrature_accuracy PRIVATE hrad_warnings hrad_transport hrad_geometry hrad_util)

# The light each kind of link carries against the exact coupling of its ends (issue 15 diagnostic; not Google Benchmark).
add_executable(link_coupling ${CMAKE_CURRENT_SOURCE_DIR}/link_coupling.cpp)
target_link_libraries(link_coupling PRIVATE hrad_warnings hrad_solver hrad_transport hrad_visibility hrad_scene)
add_executable(buried_light ${CMAKE_CURRENT_SOURCE_DIR}/buried_light.cpp)
target_link_libraries(buried_light PRIVATE hrad_warnings hrad_solver hrad_visibility hrad_scene)
add_executable(gather_check ${CMAKE_CURRENT_SOURCE_DIR}/gather_check.cpp)
target_link_libraries(gather_check PRIVATE hrad_warnings hrad_solver hrad_visibility hrad_scene)
add_executable(visibility_bias ${CMAKE_CURRENT_SOURCE_DIR}/visibility_bias.cpp)
target_link_libraries(visibility_bias PRIVATE hrad_warnings hrad_solver hrad_transport hrad_hierarchy hrad_visibility hrad_scene)
