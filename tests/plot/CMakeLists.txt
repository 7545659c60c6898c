teletune_test(test_plot SOURCES test_heatmap.cpp test_plot.cpp LIBS teletune::plot teletune::core)
