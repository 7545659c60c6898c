teletune_test(test_plot SOURCES test_heatmap.cpp LIBS teletune::plot teletune::core)
