# The files docs/writing_a_plugin.md reproduces in full (a heading
# ### `path` and a code block) are the repository's files, byte for byte
# (listings_check.py)
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME docs.listings_are_the_files
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/listings_check.py
            --source ${PROJECT_SOURCE_DIR} docs/writing_a_plugin.md)
  set_tests_properties(docs.listings_are_the_files PROPERTIES LABELS docs)
endif()
