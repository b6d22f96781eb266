semfield_add_module(plot
  SOURCES line_chart.cpp picture.cpp
  DEPS semfield_core semfield_io ${OpenCV_LIBS} fmt::fmt)
