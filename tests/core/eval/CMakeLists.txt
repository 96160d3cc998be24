# tests of core/eval
percept_add_test(eval_test confusion_test.cc)
