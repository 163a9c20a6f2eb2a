# One test binary per module folder; every *_test.cpp in it is compiled in.
function(hrad_module_tests name dir)
  file(GLOB _t CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(_t)
    hrad_gtest(${name} SOURCES ${_t} LIBS ${ARGN})
  endif()
endfunction()

hrad_module_tests(util_tests util hrad_util hrad_geometry)
hrad_module_tests(storage_tests storage hrad_storage)
hrad_module_tests(scene_tests scene hrad_scene)
hrad_module_tests(visibility_tests visibility hrad_visibility)
hrad_module_tests(reference_tests reference hrad_reference)
hrad_module_tests(transport_tests transport hrad_transport)
hrad_module_tests(hierarchy_tests hierarchy hrad_hierarchy)
hrad_module_tests(solver_tests solver hrad_solver hrad_scene hrad_reference hrad_output)
# Solver cases that take minutes (reflectance 0.99): not in the default suite.
hrad_gtest(solver_slow_tests SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/solver/slow/bright_scenes_slow_test.cpp
           LIBS hrad_solver hrad_scene LABELS slow)
hrad_module_tests(output_tests output hrad_output hrad_solver hrad_render)
hrad_module_tests(render_tests render hrad_render)
hrad_module_tests(cli_tests cli nlohmann_json::nlohmann_json)
add_dependencies(cli_tests hrad)

# Large presets: minutes and gigabytes, so labelled slow (not in the default suite).
foreach(case "XL;5000000" "XXL;20000000")
  list(GET case 0 preset)
  list(GET case 1 target)
  add_test(NAME hall_count_${preset}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/hall_count.sh $<TARGET_FILE:hrad> ${preset} ${target})
  set_tests_properties(hall_count_${preset} PROPERTIES LABELS slow TIMEOUT 3600)
endforeach()

# The README's main-job command on a fresh clone of the committed tree.
add_test(NAME fresh_clone_main_job COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/fresh_clone.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(fresh_clone_main_job PROPERTIES LABELS slow TIMEOUT 1800)

# Blender Cycles against hrad on the Cornell box: opt in with -L external.
add_test(NAME blender_cycles_cornell
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/external/blender_cornell.sh $<TARGET_FILE:hrad>)
set_tests_properties(blender_cycles_cornell PROPERTIES LABELS external TIMEOUT 1800)

# kill -9 at random moments and resume: the uninterrupted result, byte for
# byte. Ten kills of each solver in the default suite; twenty of a longer
# solve (epsilon 3e-6) labelled slow.
foreach(algorithm shoot hrc)
  add_test(NAME kill_resume_${algorithm}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh $<TARGET_FILE:hrad> 10 ${algorithm})
  set_tests_properties(kill_resume_${algorithm} PROPERTIES TIMEOUT 900)  # sanitizer builds: 200 s and more
  add_test(NAME kill_resume_${algorithm}_20
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh $<TARGET_FILE:hrad> 20 ${algorithm} 3e-6)
  set_tests_properties(kill_resume_${algorithm}_20 PROPERTIES LABELS slow TIMEOUT 1800)
endforeach()
# Under a budget: link branches paged to the same store as the checkpoints.
add_test(NAME kill_resume_shoot_paged
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh $<TARGET_FILE:hrad> 10 shoot 2e-5 250KB)
set_tests_properties(kill_resume_shoot_paged PROPERTIES TIMEOUT 900)
# SH under 6 MiB: its radiosity textures paged (minutes a solve: slow).
add_test(NAME kill_resume_shoot_textures
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kill_resume.sh $<TARGET_FILE:hrad> 5 shoot 1e-4 6MiB SH)
set_tests_properties(kill_resume_shoot_textures PROPERTIES LABELS slow TIMEOUT 3600)
# hrad batch: five scenes, one broken and one killed mid-solve, then the
# same batch again (skips the finished, resumes the killed).
add_test(NAME batch_kill_resume COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/batch.sh $<TARGET_FILE:hrad>)
set_tests_properties(batch_kill_resume PROPERTIES TIMEOUT 600)
