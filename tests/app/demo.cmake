# Unit tests of the demo's report and SVG plot writer (app/report.hpp, app/plot.hpp).
if(TARGET clothmix_app)
  clothmix_add_test(app_report_tests
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/plot_test.cpp ${CMAKE_CURRENT_LIST_DIR}/report_test.cpp
    LIBS clothmix_app nlohmann_json::nlohmann_json)
endif()
