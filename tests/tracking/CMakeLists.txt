# tests of drn::tracking
