# tests of core/amn
