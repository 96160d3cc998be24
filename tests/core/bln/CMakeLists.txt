percept_add_test(bln_test network_test.cc discretizer_test.cc)
