semfield_add_test(plot_test SOURCES line_chart_test.cpp)
