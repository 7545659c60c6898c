# One subdirectory per library; dependencies point one way:
#   core <- network <- tuning ; core <- ident ; control (Eigen only) <- control_io (JSON)
#   core <- haptic (Z-width of a sampled virtual wall)
foreach(_lib core plot control control_io network tuning ident sim haptic)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_lib}/CMakeLists.txt)
    add_subdirectory(${_lib})
  endif()
endforeach()
