# tests of drn::detection
