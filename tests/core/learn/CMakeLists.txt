# tests of core/learn: min-cut, alpha-expansion, max-margin learning
percept_add_test(learn_test min_cut_test.cc alpha_expansion_test.cc max_margin_test.cc)
