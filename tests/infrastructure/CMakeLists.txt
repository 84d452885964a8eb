# Suites of the infrastructure layer.
boptgmm_add_test(test_infrastructure_log SOURCES test_log.cc LIBS boptgmm::infrastructure)
