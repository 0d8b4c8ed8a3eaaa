# Unit tests of mixing recipes (app/recipe.hpp).
if(TARGET clothmix_app)
  clothmix_add_test(app_recipe_tests
    SOURCES ${CMAKE_CURRENT_LIST_DIR}/recipe_test.cpp
    LIBS clothmix_app)
endif()
