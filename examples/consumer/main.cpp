// Loads a radar configuration with an installed drn and prints what it implies.
//   drn_consumer configs/awr1843_drone.cfg
#include <iostream>

#include "drn/data/errors.hpp"
#include "drn/data/frame_cube.hpp"
#include "drn/data/radar_config.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: drn_consumer RADAR.cfg\n";
    return 2;
  }
  try {
    const drn::RadarConfig config = drn::load_radar(argv[1]);
    const drn::CubeShape shape = config.cube_shape();
    drn::FrameCube frame(shape);  // one frame of ADC samples, DCA1000 order
    std::cout << "loops=" << shape.loops << " slots=" << shape.slots << " rx=" << shape.rx
              << " samples=" << shape.samples << " wavelength_m=" << config.wavelength_m()
              << " frame_samples=" << frame.size() << "\n";
  } catch (const drn::InputError& e) {
    std::cerr << "drn_consumer: " << e.what() << "\n";
    return 2;
  }
  return 0;
}
