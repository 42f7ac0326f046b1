# tests of drn::data
