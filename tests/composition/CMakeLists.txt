# Suites of the composition layer.
boptgmm_add_test(test_composition_component_graph SOURCES test_component_graph.cc LIBS boptgmm::component_graph)
