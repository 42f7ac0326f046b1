# tests of drn::dsp
