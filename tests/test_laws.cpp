// The law interface from the rig's side: finding and checking a law's library, reading its
// keys (file:line:key errors, --set, live changes), running it behind ControlLaw (a law that
// throws or returns a non-finite current gives the safe state), and the bumpless switch.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "controller/bumpless_blend.hpp"
#include "controller/control_law.hpp"
#include "controller/law_library.hpp"
#include "experiment/config.hpp"
#include "experiment/live_settings.hpp"

namespace fs = std::filesystem;
using namespace hil;
using namespace hil::control;

namespace {
// The slot of a law of its own in a run's law values.
constexpr std::size_t kOwn = control::slot_of(control::ControlMode::kExternal);

const std::string kSource = HIL_SOURCE_DIR;
std::string test_law(const std::string& fault) {
  return (fs::path(HIL_BIN_DIR).parent_path() / "lib/test_laws" / ("libfaulty_" + fault + ".so"))
      .string();
}

// The adaptive experiment with its law replaced by `law_lines`, and `extra` appended.
class LawConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hil_laws_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    fs::copy_file(kSource + "/config/plant/table1.toml", dir_ / "plant.toml",
                  fs::copy_options::overwrite_existing);
    std::ifstream in(kSource + "/config/experiments/adaptive.toml");
    base_ = std::string(std::istreambuf_iterator<char>(in), {});
    replace(base_, "../plant/table1.toml", "plant.toml");
  }
  void TearDown() override { fs::remove_all(dir_); }
  static void replace(std::string& text, const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
  }
  std::string write(const std::string& law_lines, const std::string& extra = "") {
    std::string text = base_;
    replace(text, "mode = \"adaptive\"", law_lines);
    const auto p = dir_ / "exp.toml";
    std::ofstream(p) << text << extra;
    return p.string();
  }
  static std::string law_lines(const std::string& fault) {
    return "law = \"faulty\"\nlaw_library = \"" + test_law(fault) + "\"";
  }
  static std::string error_of(const Expected<rig::ExperimentSettings>& r) {
    EXPECT_FALSE(r.has_value());
    return r ? "" : r.error().message;
  }
  fs::path dir_;
  std::string base_;
};

}  // namespace

TEST(LawLibrary, RefusesEachBrokenLibraryByName) {
  const auto missing = load_law("faulty", "/nonexistent/libfaulty.so");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("/nonexistent/libfaulty.so': no such file"),
            std::string::npos)
      << missing.error().message;
  const auto no_symbol = load_law("faulty", test_law("no_symbol"));
  ASSERT_FALSE(no_symbol);
  EXPECT_NE(no_symbol.error().message.find("has no symbol 'ehs_hil_law'"), std::string::npos)
      << no_symbol.error().message;
  const auto abi = load_law("faulty", test_law("abi"));
  ASSERT_FALSE(abi);
  EXPECT_NE(
      abi.error().message.find("built for law ABI version " + std::to_string(kLawAbiVersion + 1)),
      std::string::npos)
      << abi.error().message;
  const auto bad_key = load_law("faulty", test_law("bad_key"));
  ASSERT_FALSE(bad_key);
  EXPECT_NE(bad_key.error().message.find("'gain': the range must be finite and hold"),
            std::string::npos)
      << bad_key.error().message;
  const auto other = load_law("sliding_mode", test_law("none"));
  ASSERT_FALSE(other);
  EXPECT_NE(other.error().message.find("holds law 'faulty', not 'sliding_mode'"), std::string::npos)
      << other.error().message;
  const auto good = load_law("faulty", test_law("none"));
  ASSERT_TRUE(good) << good.error().message;
  EXPECT_EQ((*good)->keys.size(), 1u);
  EXPECT_STREQ((*good)->signal_names[0], "error_m");
}

TEST(LawLibrary, TheRigsOwnLawsAreFoundByName) {
  for (const char* name : {"sliding_mode", "adrc"}) {
    const auto d = load_law(name, (fs::path(HIL_BIN_DIR).parent_path() / "lib/ehs_hil/laws" /
                                   (std::string("lib") + name + ".so"))
                                      .string());
    ASSERT_TRUE(d) << d.error().message;
    EXPECT_STREQ((*d)->name, name);
    EXPECT_FALSE((*d)->keys.empty());
  }
}

TEST_F(LawConfigTest, KeysAreReadCheckedAndSet) {
  const auto ok = rig::load_experiment(write(law_lines("none")), {});
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->control.mode, ControlMode::kExternal);
  EXPECT_EQ(ok->control.law_values[kOwn][0], 1000.0);  // the key's initial value
  const auto set =
      rig::load_experiment(write(law_lines("none")), {"controller.faulty.gain_ma_per_m=2500"});
  ASSERT_TRUE(set) << set.error().message;
  EXPECT_EQ(set->control.law_values[kOwn][0], 2500.0);
  const auto path = write(law_lines("none"), "\n[controller.faulty]\ngain_ma_per_m = 1e9\n");
  const auto msg = error_of(rig::load_experiment(path, {}));
  EXPECT_NE(msg.find(path + ":"), std::string::npos) << msg;
  EXPECT_NE(msg.find("controller.faulty.gain_ma_per_m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("must be in [0, 100000]"), std::string::npos) << msg;
  const auto unknown = error_of(
      rig::load_experiment(write(law_lines("none"), "\n[controller.faulty]\ngain = 3\n"), {}));
  EXPECT_NE(unknown.find("unknown key 'controller.faulty.gain'"), std::string::npos) << unknown;
  const auto missing = error_of(
      rig::load_experiment(write("law = \"faulty\"\nlaw_library = \"no/such/libfaulty.so\""), {}));
  EXPECT_NE(missing.find("controller.law_library"), std::string::npos) << missing;
  EXPECT_NE(missing.find("no such file"), std::string::npos) << missing;
  const auto reserved = error_of(rig::load_experiment(write("law = \"timing\""), {}));
  EXPECT_NE(reserved.find("is a section of [controller]"), std::string::npos) << reserved;
}

// A --set of the law replaces the file's choice whichever spelling the file used (mode here,
// law below), with the library that went with it; the file's section of the law it replaced
// is still checked, but does not stop the run.
TEST_F(LawConfigTest, ASetOfTheLawReplacesTheFilesChoice) {
  const std::vector<std::string> mine = {"controller.law=\"faulty\"",
                                         "controller.law_library=\"" + test_law("none") + "\""};
  const auto over_mode = rig::load_experiment(write("mode = \"adaptive\""), mine);
  ASSERT_TRUE(over_mode) << over_mode.error().message;
  EXPECT_EQ(over_mode->control.law_name, "faulty");
  const auto older = rig::load_experiment(
      write("mode = \"adaptive\""),
      {"controller.mode=\"faulty\"", "controller.law_library=\"" + test_law("none") + "\""});
  ASSERT_TRUE(older) << older.error().message;
  EXPECT_EQ(older->control.law_name, "faulty");
  // The file names a law of the rig's laws folder with its section; --set names another.
  const std::string sliding = "\n[controller.sliding_mode]\nlambda_per_s = 150.0\n";
  const auto over_law = rig::load_experiment(write("law = \"sliding_mode\"", sliding), mine);
  ASSERT_TRUE(over_law) << over_law.error().message;
  EXPECT_EQ(over_law->control.law_name, "faulty");
  // Back to a built-in law: the file's library is not carried over to it.
  const auto builtin = rig::load_experiment(write(law_lines("none")), {"controller.law=pid"});
  ASSERT_TRUE(builtin) << builtin.error().message;
  EXPECT_EQ(builtin->control.mode, ControlMode::kPid);
  // The section of a known law that the run does not use is still validated ...
  const auto bad = error_of(rig::load_experiment(
      write("law = \"sliding_mode\"", "\n[controller.sliding_mode]\nlambda_per_s = -1.0\n"), mine));
  EXPECT_NE(bad.find("controller.sliding_mode.lambda_per_s"), std::string::npos) << bad;
  const auto typo = error_of(rig::load_experiment(
      write("law = \"sliding_mode\"", "\n[controller.sliding_mode]\nlamda_per_s = 150.0\n"), mine));
  EXPECT_NE(typo.find("unknown key 'controller.sliding_mode.lamda_per_s'"), std::string::npos)
      << typo;
  // ... and a section of no known law is an unknown key, as before.
  const auto none = error_of(rig::load_experiment(
      write("mode = \"adaptive\"", "\n[controller.no_such_law]\nk = 1.0\n"), mine));
  EXPECT_NE(none.find("unknown key 'controller.no_such_law'"), std::string::npos) << none;
}

TEST_F(LawConfigTest, TheLawsLiveKeysChangeWhileItRuns) {
  const auto cfg = rig::load_experiment(write(law_lines("none")), {});
  ASSERT_TRUE(cfg) << cfg.error().message;
  auto live = rig::LiveConfig::from(*cfg);
  ASSERT_TRUE(live) << live.error().message;
  const auto changed = live->check("controller.faulty.gain_ma_per_m=1500");
  ASSERT_TRUE(changed) << changed.error().message;
  EXPECT_EQ(changed->law_values[kOwn][0], 1500.0);
  const auto out_of_range = live->check("controller.faulty.gain_ma_per_m=-1");
  ASSERT_FALSE(out_of_range);
  EXPECT_NE(out_of_range.error().message.find("controller.faulty.gain_ma_per_m"),
            std::string::npos);
  const auto schedule = rig::load_experiment(
      write(law_lines("none"),
            "\n[[schedule]]\ntime_s = 1.0\nset = \"controller.faulty.gain_ma_per_m=3000\"\n"),
      {});
  ASSERT_TRUE(schedule) << schedule.error().message;
  ASSERT_EQ(schedule->schedule.size(), 1u);
  EXPECT_EQ(schedule->schedule[0].live.law_values[kOwn][0], 3000.0);
}

namespace {

// A law of the faulty library behind ControlLaw, stepped from t = 0 every millisecond.
struct Stepped {
  std::vector<ControlOutput> outputs;
};
// The settings of the faulty library's law `fault` with its gain.
ControlSettings faulty_settings(const std::string& fault, double gain) {
  ControlSettings s;
  s.mode = ControlMode::kExternal;
  s.law_name = "faulty";
  auto d = load_law("faulty", test_law(fault));
  EXPECT_TRUE(d) << d.error().message;
  if (d) s.law = *d;
  s.law_values[kOwn][0] = gain;
  s.identification.theta_initial = kTable2SetValues;
  return s;
}

Stepped step_faulty(const std::string& fault, int steps) {
  ControlSettings s = faulty_settings(fault, 1000.0);
  s.reference.kind = SignalKind::kMultiSine;
  s.reference.tone_count = 1;
  s.reference.tones[0] = {0.01, 0.5, 0.0};
  auto law = ControlLaw::create(s);
  EXPECT_TRUE(law) << law.error().message;
  Stepped r;
  for (int k = 0; k < steps; ++k) {
    auto out = law->update(k * 1e-3, {0.0, 0.0, 1e6, 0.0, 0.0}, SensorVerdict::healthy());
    law->finish(out);
    r.outputs.push_back(out);
  }
  return r;
}

}  // namespace

// HIL_EXPORT_LAW's create() refuses by returning nullptr with the law's reason: asked through
// T::refuse, or a constructor that throws; the exception never reaches the rig.
TEST(LawFaults, ALawThatRefusesToStartGivesItsReason) {
  const auto made = [](const std::string& fault, double gain) {
    return ControlLaw::create(faulty_settings(fault, gain));
  };
  const auto refused = made("refuses", 6000.0);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().message,
            "controller.law 'faulty' refused to start: gain_ma_per_m above 5000 saturates the "
            "valve on 2 mm");
  EXPECT_TRUE(made("refuses", 4000.0)) << "refuse() returned nullptr: the law is made";
  const auto threw = made("ctor_throws", 1000.0);
  ASSERT_FALSE(threw);
  EXPECT_EQ(threw.error().message,
            "controller.law 'faulty' refused to start: faulty law: a period of 1 ms is not "
            "supported");
  // The reason of the last refusal does not stick to the next create() of the same library.
  EXPECT_TRUE(made("refuses", 1000.0));
}

TEST(LawFaults, AThrowingLawGivesTheSafeStateForTheRestOfTheRun) {
  const Stepped r = step_faulty("throws", 1500);
  EXPECT_EQ(r.outputs[999].phase, Phase::kLaw);
  EXPECT_NE(r.outputs[999].u_ma, 0.0);
  for (int k = 1000; k < 1500; ++k) {
    ASSERT_EQ(r.outputs[k].phase, Phase::kSafe) << k;
    ASSERT_EQ(r.outputs[k].u_ma, 0.0) << k;
    ASSERT_EQ(r.outputs[k].law_fault, ControlOutput::LawFault::kThrew) << k;
  }
}

TEST(LawFaults, ANonFiniteCurrentGivesTheSafeState) {
  const Stepped r = step_faulty("nan", 1200);
  EXPECT_EQ(r.outputs[999].law_fault, ControlOutput::LawFault::kNone);
  EXPECT_NEAR(r.outputs[999].signals[0], 0.01 * std::sin(2 * M_PI * 0.5 * 0.999), 1e-12);
  for (int k = 1000; k < 1200; ++k) {
    ASSERT_EQ(r.outputs[k].phase, Phase::kSafe) << k;
    ASSERT_EQ(r.outputs[k].u_ma, 0.0) << k;
    ASSERT_EQ(r.outputs[k].law_fault, ControlOutput::LawFault::kNonFinite) << k;
  }
}

TEST(BumplessBlend, TheSwitchContinuesTheCommandAndTheOffsetDecays) {
  BumplessBlend b(0.05, 1e-3);
  b.start(0.86, -10.0);
  EXPECT_NEAR(b.apply(-10.0), 0.86, 1e-12);
  double u = 0.0;
  for (int k = 1; k <= 50; ++k) u = b.apply(-10.0);
  // After one time constant (50 periods of 1 ms) e^-1 of the offset is left.
  EXPECT_NEAR(u, -10.0 + 10.86 * std::exp(-1.0), 1e-9);
  BumplessBlend none(0.0, 1e-3);
  none.start(0.86, -10.0);
  EXPECT_DOUBLE_EQ(none.apply(-10.0), -10.0);
}

// Each process resolves its own part once: the plant's loader leaves the controller's law
// unloaded (a library that is no law at all still loads there) and carries its keys to the
// controller, which checks them; the controller's loader loads the law.
TEST_F(LawConfigTest, ThePlantsProcessDoesNotLoadTheControllersLaw) {
  const auto not_a_law = (dir_ / "libnot_a_law.so").string();
  std::ofstream(not_a_law) << "not an ELF file\n";
  const std::string lines = "law = \"faulty\"\nlaw_library = \"" + not_a_law + "\"";
  const auto plant = rig::load_experiment(
      write(lines, "\n[controller.faulty]\ngain_ma_per_m = -3\n"), {}, rig::Resolve::kPlant);
  ASSERT_TRUE(plant) << plant.error().message;
  EXPECT_EQ(plant->control.law, nullptr);
  EXPECT_TRUE(plant->control.law_unresolved);
  EXPECT_EQ(plant->control.mode, ControlMode::kExternal);
  const auto controller =
      error_of(rig::load_experiment(write(lines), {}, rig::Resolve::kController));
  EXPECT_NE(controller.find("cannot load"), std::string::npos) << controller;
  // The plant's console carries a change of the law's keys (the controller judges it) and
  // still refuses a key of no law the run holds.
  auto live = rig::LiveConfig::from(*plant);
  ASSERT_TRUE(live) << live.error().message;
  EXPECT_TRUE(live->check("controller.faulty.gain_ma_per_m=1500"));
  EXPECT_TRUE(live->check("controller.pid.kp=900"));
  EXPECT_FALSE(live->check("controller.other.gain_ma_per_m=1500"));
  // The controller's side of the same run with a real law: loaded, its keys checked.
  const auto real = rig::load_experiment(write(law_lines("none")), {}, rig::Resolve::kController);
  ASSERT_TRUE(real) << real.error().message;
  ASSERT_NE(real->control.law, nullptr);
  EXPECT_FALSE(real->control.law_unresolved);
}
