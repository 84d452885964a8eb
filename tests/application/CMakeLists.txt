# Suites of the application layer.
boptgmm_add_test(test_application_episodes SOURCES test_episodes.cc LIBS boptgmm::application boptgmm::infrastructure)
boptgmm_add_test(test_application_environment SOURCES test_environment_contract.cc
  LIBS boptgmm::application boptgmm_allocation_counter)
boptgmm_add_test(test_application SOURCES test_use_cases.cc LIBS boptgmm::application)
boptgmm_add_test(test_application_trial_store SOURCES test_trial_store.cc LIBS boptgmm::application)
boptgmm_add_test(test_application_report SOURCES test_report_runs.cc LIBS boptgmm::application)
boptgmm_add_test(test_application_optimize SOURCES test_optimize_run.cc LIBS boptgmm::application boptgmm::infrastructure)
boptgmm_add_test(test_application_aborted SOURCES test_aborted_episodes.cc LIBS boptgmm::application boptgmm::infrastructure)
boptgmm_add_test(test_application_settings SOURCES test_optimize_settings.cc LIBS boptgmm::application)
boptgmm_add_test(test_application_sensing SOURCES test_sensed_episodes.cc test_sensor_agreement.cc
  LIBS boptgmm::application boptgmm::infrastructure boptgmm_allocation_counter)
