# Suites of the domain layer.
boptgmm_add_test(test_domain_gmr
  SOURCES test_gmr.cc test_stability.cc test_rollout.cc
  LIBS boptgmm::domain boptgmm_allocation_counter boptgmm_test_models)
boptgmm_add_test(test_domain_update SOURCES test_update_space.cc LIBS boptgmm::domain)
boptgmm_add_test(test_domain_surrogate
  SOURCES test_sobol.cc test_random_forest.cc test_acquisition.cc
  LIBS boptgmm::domain boptgmm_allocation_counter boptgmm_test_models)
boptgmm_add_test(test_domain_gmm
  SOURCES test_gmm.cc test_em.cc test_demonstration.cc test_bits.cc LIBS boptgmm::domain)
boptgmm_add_test(test_domain_optimizer
  SOURCES test_search_space.cc test_acquisition_maximizer.cc test_local_gp.cc test_optimizer.cc
  LIBS boptgmm::domain)
