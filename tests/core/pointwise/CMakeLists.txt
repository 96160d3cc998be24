# tests of core/pointwise
