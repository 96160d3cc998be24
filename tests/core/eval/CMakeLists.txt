# tests of core/eval
percept_add_test(eval_test adjusted_rand_test.cc confusion_test.cc)
