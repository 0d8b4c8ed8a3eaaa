include(GoogleTest)
# One folder per library module (tests/<module>/<unit>_test.cpp mirrors include/clothmix/<module>/),
# plus cli/ (end-to-end through the built executable) and interop/ (real third-party clients).
foreach(dir core mesh io sim ica synth app server cli interop viewer)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
