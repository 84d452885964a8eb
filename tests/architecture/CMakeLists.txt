boptgmm_add_test(test_architecture
  SOURCES include_rules.cc architecture_test.cc doc_references.cc doc_references_test.cc)
