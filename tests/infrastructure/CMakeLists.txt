# Suites of the infrastructure layer.
boptgmm_add_test(test_infrastructure_log SOURCES test_log.cc LIBS boptgmm::infrastructure)
boptgmm_add_test(test_infrastructure_signals SOURCES test_signals.cc LIBS boptgmm::infrastructure)
boptgmm_add_test(test_infrastructure_clocks SOURCES test_clocks.cc LIBS boptgmm::infrastructure)
boptgmm_add_test(test_infrastructure_progress SOURCES test_progress.cc LIBS boptgmm::infrastructure)
boptgmm_add_test(test_infrastructure_thread_pool SOURCES test_thread_pool.cc
  LIBS boptgmm::infrastructure)
boptgmm_add_test(test_infrastructure_operator SOURCES test_terminal_operator.cc
  LIBS boptgmm::infrastructure)
