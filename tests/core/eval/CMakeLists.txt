# tests of core/eval
