# Line plots to PNG/SVG through PLplot's cairo driver.
teletune_library(plot DEPS teletune::core PRIVATE_DEPS PkgConfig::PLPLOT
                 PRIVATE_PACKAGES "PKGCONFIG PLPLOT plplot" PC_REQUIRES_PRIVATE plplot)

# Issue 17, fast start: the lean `teletune` executable plots through a forwarding shim
# (src/lazy/plot_lazy.cpp, one line per function of plot.hpp in src/lazy/plot_api.inc) that loads
# the plotting plug-in teletune-plot.so (plot.cpp with PLplot and cairo) on the first call. The
# plug-in leaves lib/core's symbols to the executable (ENABLE_EXPORTS there), so its temporary plot
# files are in the executable's registry of outputs that the interrupt watchdog cleans up.
# Both are internal to the CLI: library users link teletune::plot itself.
# format.cpp (file formats by extension, the number formatter: no PLplot) is in both parts.
add_library(teletune_plot_lazy STATIC src/lazy/plot_lazy.cpp src/format.cpp)
target_include_directories(teletune_plot_lazy PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/lazy)
target_link_libraries(teletune_plot_lazy PUBLIC teletune::core PRIVATE fmt::fmt ${CMAKE_DL_LIBS})
target_compile_definitions(teletune_plot_lazy PRIVATE TELETUNE_PLUGIN_RELDIR="${TELETUNE_PLUGIN_RELDIR}")
teletune_warnings(teletune_plot_lazy)

add_library(teletune_plot_backend MODULE src/plot.cpp src/format.cpp src/lazy/plot_backend.cpp)
target_include_directories(teletune_plot_backend PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
                           ${CMAKE_CURRENT_SOURCE_DIR}/src/lazy $<TARGET_PROPERTY:teletune_core,INTERFACE_INCLUDE_DIRECTORIES>)
target_link_libraries(teletune_plot_backend PRIVATE PkgConfig::PLPLOT fmt::fmt)
target_link_options(teletune_plot_backend PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/lazy/plot_backend.map)
set_target_properties(teletune_plot_backend PROPERTIES PREFIX "" OUTPUT_NAME teletune-plot
  LIBRARY_OUTPUT_DIRECTORY ${TELETUNE_PLUGIN_BUILD_DIR}
  LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/lazy/plot_backend.map)
teletune_warnings(teletune_plot_backend)
install(TARGETS teletune_plot_backend LIBRARY DESTINATION ${TELETUNE_PLUGIN_INSTALL_DIR})
