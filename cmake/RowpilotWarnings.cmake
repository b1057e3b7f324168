add_library(rowpilot_warnings INTERFACE)
target_compile_options(rowpilot_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  -Wdouble-promotion -Wimplicit-fallthrough)
if(ROWPILOT_WERROR)
  target_compile_options(rowpilot_warnings INTERFACE -Werror)
endif()
