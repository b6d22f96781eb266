semfield_add_test(workflow_test SOURCES workflow_test.cpp)
semfield_add_test(batch_test SOURCES batch_test.cpp)
