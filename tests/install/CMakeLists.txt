# Issue 17: install into a temporary prefix and build an out-of-tree consumer against it
# (test_install.sh). Not under sanitizers: the consumer is built without them, and it checks
# packaging, not numerics.
if(TELETUNE_SANITIZE)
  return()
endif()
add_test(NAME install_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES TIMEOUT 300 LABELS "install")
