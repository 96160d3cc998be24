# tests of core/cloud
