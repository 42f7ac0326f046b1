// drn demo [--out DIR] [--frames N] [--seed S]: the main job on its embedded default.
// Writes the embedded default radar (configs/awr1843_drone.cfg) and scene (scenes/default.json)
// into DIR, synthesizes a capture of that scene with `drn synth` and processes it with
// `drn process`, so a fresh checkout shows the whole chain with no input files. The two steps run
// as child processes of this same executable, exactly as a user would type them.
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "demo_defaults.hpp"  // generated: kDefaultRadarCfg, kDefaultScene
#include "drn/data/errors.hpp"

namespace drn::cli {

namespace {

struct DemoOptions {
  std::string out = "out/demo";
  int frames = 8;
  unsigned long seed = 1;
  int threads = 2;
};

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  if (!f) throw InputError("cannot write '" + path.string() + "'");
}

// Runs this executable with `args` and returns its exit code (-1 if it could not start).
int run_self(const std::vector<std::string>& args) {
  const std::string self = std::filesystem::canonical("/proc/self/exe").string();
  std::cout << "$ drn";
  for (const auto& a : args) std::cout << ' ' << a;
  std::cout << std::endl;
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(self.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    execv(self.c_str(), argv.data());
    _exit(127);
  }
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void run_demo(const DemoOptions& o) {
  const std::filesystem::path dir(o.out);
  std::filesystem::create_directories(dir);
  const auto radar = dir / "radar.cfg";
  const auto scene = dir / "scene.json";
  write_file(radar, kDefaultRadarCfg);
  write_file(scene, kDefaultScene);
  const auto capture = dir / "capture.npy";
  int rc = run_self({"synth", "--radar", radar.string(), "--scene", scene.string(), "--out", capture.string(),
                     "--frames", std::to_string(o.frames), "--seed", std::to_string(o.seed)});
  if (rc != 0) throw InputError("demo: drn synth failed with exit code " + std::to_string(rc));
  rc = run_self({"process", capture.string(), "--radar", radar.string(), "--out", (dir / "processed").string(),
                 "--threads", std::to_string(o.threads)});
  if (rc != 0) throw InputError("demo: drn process failed with exit code " + std::to_string(rc));
  std::cout << "demo: pictures in " << (dir / "processed").string()
            << "/range_doppler.png and range_azimuth.png, detections in detections.csv, truth beside "
            << capture.string() << "\n";
}

}  // namespace

void register_demo(CLI::App& app) {
  auto opts = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand("demo", "Synthesize the embedded default scene and process it (no input needed)");
  cmd->add_option("--out", opts->out, "Output directory")->capture_default_str();
  cmd->add_option("--frames", opts->frames, "Frames to synthesize")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd->add_option("--seed", opts->seed, "Noise seed")->capture_default_str();
  cmd->add_option("--threads", opts->threads, "Processing threads")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->callback([opts] { run_demo(*opts); });
}

}  // namespace drn::cli
