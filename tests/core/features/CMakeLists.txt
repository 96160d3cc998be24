# tests of core/features
