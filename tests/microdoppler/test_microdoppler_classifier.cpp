// Classifier: held-out accuracy of the committed model at SNR >= 10 dB, cross-profile
// classification, deterministic retraining, model-file versioning.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "drn/data/errors.hpp"
#include "drn/microdoppler/classifier.hpp"
#include "drn/microdoppler/study.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

namespace fs = std::filesystem;
const char* kModel = "models/microdoppler_rtrees.yml.gz";

using drn::test::read_file;

TEST(MicroDopplerClassifier, CommittedModelHeldOutAccuracyAtTenDbAndAbove) {
  // 96 dwells (24 per class) of seed 4242 -- training used seed 1 (see the model's provenance) and
  // the two dwell streams share no seed -- SNR uniform in [10, 25] dB. Bar: >= 0.95.
  const MicroDopplerClassifier model = MicroDopplerClassifier::load(kModel);
  EXPECT_NE(model.provenance().find("--seed 1 "), std::string::npos) << model.provenance();
  StudySpec spec;
  spec.seed = 4242;
  spec.dwells = 96;
  spec.snr_lo_db = 10;
  spec.snr_hi_db = 25;
  spec.threads = 2;
  const LabelledDwells d = generate_labelled_dwells(default_micro_doppler_radar(), spec);
  const ConfusionMatrix cm = evaluate(model, d);
  EXPECT_GE(cm.accuracy(), 0.95) << cm.format();
}

TEST(MicroDopplerClassifier, ModelOfOneProfileClassifiesAnother) {
  // The committed model was trained on the 50 kHz, 1-RX, 32-sample profile; these dwells come from
  // a 33 kHz, 2-RX, 64-sample profile at 77.5 GHz with another range resolution and dwell length.
  // Features are in m/s, Hz and s, so the model applies: >= 0.9 on 48 dwells at 12..25 dB.
  const MicroDopplerClassifier model = MicroDopplerClassifier::load(kModel);
  StudySpec spec;
  spec.seed = 99;
  spec.dwells = 48;
  spec.snr_lo_db = 12;
  spec.snr_hi_db = 25;
  spec.threads = 2;
  const LabelledDwells d = generate_labelled_dwells(load_radar("configs/microdoppler_33khz_2rx.cfg"), spec);
  const ConfusionMatrix cm = evaluate(model, d);
  EXPECT_GE(cm.accuracy(), 0.9) << cm.format();
}

TEST(MicroDopplerClassifier, TrainingIsDeterministic) {
  // Same seed, same dwells: the same model file, byte for byte (what makes the committed model
  // reproducible from `drn microdoppler train`).
  StudySpec spec;
  spec.seed = 5;
  spec.dwells = 24;
  const LabelledDwells d1 = generate_labelled_dwells(default_micro_doppler_radar(), spec);
  spec.threads = 2;  // the worker count must not matter
  const LabelledDwells d2 = generate_labelled_dwells(default_micro_doppler_radar(), spec);
  ASSERT_EQ(d1.features, d2.features);
  const drn::test::ScratchDir dir("md-train", drn::test::ScratchDir::Medium::kTempDir);
  MicroDopplerClassifier::train(d1.features, d1.labels, ModelKind::kRandomTrees, 5).save(dir / "a.yml");
  MicroDopplerClassifier::train(d2.features, d2.labels, ModelKind::kRandomTrees, 5).save(dir / "b.yml");
  EXPECT_EQ(read_file(dir / "a.yml"), read_file(dir / "b.yml"));
  // and it reads back to the same predictions
  const MicroDopplerClassifier back = MicroDopplerClassifier::load(dir / "a.yml");
  const MicroDopplerClassifier again = MicroDopplerClassifier::load(dir / "b.yml");
  for (const auto& f : d1.features) {
    EXPECT_EQ(back.predict(f).target_class, again.predict(f).target_class);
    EXPECT_EQ(back.predict(f).probability, again.predict(f).probability);
  }
}

TEST(MicroDopplerClassifier, ModelFileOfAnotherVersionIsRefused) {
  const drn::test::ScratchDir dir("md-version", drn::test::ScratchDir::Medium::kTempDir);
  StudySpec spec;
  spec.seed = 6;
  spec.dwells = 8;
  const LabelledDwells d = generate_labelled_dwells(default_micro_doppler_radar(), spec);
  MicroDopplerClassifier::train(d.features, d.labels, ModelKind::kRandomTrees, 6).save(dir / "v1.yml");
  EXPECT_NO_THROW(MicroDopplerClassifier::load(dir / "v1.yml"));
  std::string text = read_file(dir / "v1.yml");
  const std::string key = "format_version: 1";
  const auto at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "format_version: 2");
  { std::ofstream(dir / "v2.yml") << text; }
  try {
    MicroDopplerClassifier::load(dir / "v2.yml");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("v2.yml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("format_version 2"), std::string::npos) << msg;
    EXPECT_NE(msg.find("reads version 1"), std::string::npos) << msg;
  }
  { std::ofstream(dir / "junk.yml") << "this is not a model\n"; }
  EXPECT_THROW(MicroDopplerClassifier::load(dir / "junk.yml"), InputError);
  { std::ofstream(dir / "other.yml") << "%YAML:1.0\n---\nformat: something-else\nformat_version: 1\n"; }
  EXPECT_THROW(MicroDopplerClassifier::load(dir / "other.yml"), InputError);
  EXPECT_THROW(MicroDopplerClassifier::load(dir / "missing.yml"), InputError);
}

TEST(MicroDopplerClassifier, TrainingInputErrors) {
  std::vector<FeatureVector> f(3);
  std::vector<TargetClass> l = {TargetClass::kDrone, TargetClass::kBird, TargetClass::kPerson};
  EXPECT_THROW(MicroDopplerClassifier::train(f, l, ModelKind::kRandomTrees, 1), InputError);  // no "none"
  l.pop_back();
  EXPECT_THROW(MicroDopplerClassifier::train(f, l, ModelKind::kRandomTrees, 1), InputError);  // sizes
}

}  // namespace
}  // namespace drn
