// Configuration loader: the shipped experiments load; every kind of bad input is rejected with
// a message naming the file, line and key. Real files in a temporary folder.
#include "config_test_fixture.hpp"

using namespace hil;
using namespace hil::rig;
using namespace hil::testing;

TEST_F(ConfigTest, EveryShippedExperimentLoads) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kSource + "/config/experiments")) {
    auto r = load_experiment(e.path().string(), {});
    EXPECT_TRUE(r.has_value()) << e.path() << ": " << (r ? "" : r.error().message);
    ++n;
  }
  EXPECT_GE(n, 7);
}

TEST_F(ConfigTest, ValidFileResolvesDefaultsAndPlantFile) {
  auto r = load_experiment(write(), {});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->name, "adaptive");
  EXPECT_EQ(r->control.mode, control::ControlMode::kAdaptive);
  EXPECT_DOUBLE_EQ(r->plant.params.bulk_modulus_pa, 1.7e9);
  EXPECT_EQ(r->wire.sensors.size(), 5u);
  EXPECT_NEAR(r->wire.sensors[kLoadPressure].eng_max, 5e7, 1e-6);
  // The resolved text holds defaults that the file did not state, and loads again.
  EXPECT_NE(r->resolved_toml.find("telemetry_decimation"), std::string::npos);
  const auto p = dir_ / "resolved.toml";
  std::ofstream(p) << r->resolved_toml;
  auto again = load_experiment(p.string(), {});
  ASSERT_TRUE(again.has_value()) << again.error().message;
  EXPECT_EQ(again->resolved_toml.substr(again->resolved_toml.find('\n')),
            r->resolved_toml.substr(r->resolved_toml.find('\n')));
}

TEST_F(ConfigTest, DefaultPlantThetaEqualsTable2) {
  auto r = load_experiment(write(), {});
  ASSERT_TRUE(r.has_value());
  const Theta th = r->plant.params.theta();
  for (int i = 0; i < kThetaCount; ++i) {
    EXPECT_NEAR(th[i] / kTable2SetValues[i], 1.0, 1e-4) << kThetaNames[i];
  }
}

TEST_F(ConfigTest, MissingRequiredKey) {
  const auto msg = error_of(load_experiment(write("theta33 = 6.2156e10", ""), {}));
  EXPECT_NE(msg.find("controller.theta_initial.theta33"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
}

TEST_F(ConfigTest, WrongTypeNamesFileLineAndKey) {
  const auto path = write("duration_s = 20", "duration_s = \"long\"");
  const auto msg = error_of(load_experiment(path, {}));
  EXPECT_NE(msg.find(path + ":"), std::string::npos) << msg;
  EXPECT_NE(msg.find(":6:"), std::string::npos) << msg;  // the line of duration_s
  EXPECT_NE(msg.find("experiment.duration_s"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected a number"), std::string::npos) << msg;
}

TEST_F(ConfigTest, OutOfRangeValue) {
  const auto msg = error_of(load_experiment(write("period_s = 0.001", "period_s = 0.0"), {}));
  EXPECT_NE(msg.find("experiment.period_s"), std::string::npos) << msg;
  EXPECT_NE(msg.find("out of range"), std::string::npos) << msg;
}

TEST_F(ConfigTest, UnknownKey) {
  const auto msg = error_of(load_experiment(
      write("[controller.identification]", "[controller.identification]\nkpp = 3"), {}));
  EXPECT_NE(msg.find("unknown key 'controller.identification.kpp'"), std::string::npos) << msg;
}

TEST_F(ConfigTest, ImpossiblePhysics) {
  auto msg = error_of(load_experiment(write(), {"plant.load_mass_kg=-100"}));
  EXPECT_NE(msg.find("plant.load_mass_kg"), std::string::npos) << msg;
  msg = error_of(load_experiment(write(), {"plant.total_volume_m3=0"}));
  EXPECT_NE(msg.find("plant.total_volume_m3"), std::string::npos) << msg;
  msg = error_of(load_experiment(write(), {"plant.rod_diameter_m=0.05"}));
  EXPECT_NE(msg.find("rod_diameter_m"), std::string::npos) << msg;
}

TEST_F(ConfigTest, SameCoreForBoth) {
  const auto msg = error_of(load_experiment(write(), {"rig.controller_core=1"}));
  EXPECT_NE(msg.find("rig.controller_core"), std::string::npos) << msg;
  EXPECT_NE(msg.find("different cores"), std::string::npos) << msg;
}

TEST_F(ConfigTest, SyntaxError) {
  const auto path = write("[controller.identification]", "[controller.identification\n");
  const auto msg = error_of(load_experiment(path, {}));
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
  EXPECT_NE(msg.find(path), std::string::npos) << msg;
}

TEST_F(ConfigTest, SetOverridesAreAppliedAndValidated) {
  auto r = load_experiment(write(), {"controller.pid.kp=800", "controller.mode=pid",
                                     "experiment.seed=7", "wire.sensors.position.noise_lsb=2.5"});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_DOUBLE_EQ(control::law_value(r->control.law_values, "pid", "kp"), 800.0);
  EXPECT_EQ(r->control.mode, control::ControlMode::kPid);
  EXPECT_EQ(r->seed, 7u);
  EXPECT_DOUBLE_EQ(r->wire.sensors[kPosition].noise_lsb, 2.5);
  EXPECT_NE(r->resolved_toml.find("kp = 800"), std::string::npos);
}

TEST_F(ConfigTest, BadSetIsRejected) {
  auto msg = error_of(load_experiment(write(), {"controller.pid.kp"}));
  EXPECT_NE(msg.find("--set 'controller.pid.kp': expected section.key=value"), std::string::npos)
      << msg;
  msg = error_of(load_experiment(write(), {"controller.pid.kp=fast"}));
  EXPECT_NE(msg.find("--set controller.pid.kp"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected a number"), std::string::npos) << msg;
  msg = error_of(load_experiment(write(), {"controller.pid.kpx=1"}));
  EXPECT_NE(msg.find("unknown key 'controller.pid.kpx'"), std::string::npos) << msg;
  msg = error_of(load_experiment(write(), {"controller.mode=fuzzy"}));
  EXPECT_NE(msg.find("'fuzzy' is not one of"), std::string::npos) << msg;
}

TEST_F(ConfigTest, PlantMaySampleFasterThanTheController) {
  auto r = load_experiment(write(), {"plant.period_s=0.00025"});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  EXPECT_EQ(r->plant_samples_per_period(), 4u);
  auto d = load_experiment(write(), {});
  ASSERT_TRUE(d.has_value());
  EXPECT_DOUBLE_EQ(d->plant.period_s, d->period_s);
  EXPECT_EQ(d->plant_samples_per_period(), 1u);
}

TEST_F(ConfigTest, MoreMalformedInputs) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"experiment.mode=\"sometimes\""}, "experiment.mode"},
      {{"rig.priority=120"}, "rig.priority"},
      {{"wire.kind=\"comedi\"", "experiment.mode=\"lockstep\""}, "wire.kind"},
      {{"wire.sensors.position.eng_max=-1.0"}, "wire.sensors.position.eng_max"},
      {{"wire.sensors.torque.eng_max=1.0"},
       "key 'wire.sensors.torque': no sensor signal 'torque' in the signal table (its sensors: "
       "position,"},
      {{"controller.backstepping.k=[1.0, 2.0]"}, "controller.backstepping.k"},
      {{"controller.identification.forgetting=1.5"}, "controller.identification.forgetting"},
      {{"controller.identification.stall_hold_s=-0.1"}, "controller.identification.stall_hold_s"},
      {{"plant.changes=[{time_s=1.0, parameter=\"nothing\", factor=2.0}]"},
       "unknown plant parameter"},
      {{"rig.instance=\"a b\""}, "rig.instance"},
      {{"experiment.plant_file=\"missing.toml\""}, "does not exist"},
      {{"plant.period_s=0.0003"}, "must divide experiment.period_s"},
      {{"plant.period_s=0.0005", "experiment.mode=\"lockstep\""}, "lock-step needs the plant"},
  };
  for (const auto& [sets, expect] : cases) {
    const auto msg = error_of(load_experiment(write(), sets));
    EXPECT_NE(msg.find(expect), std::string::npos) << sets[0] << " -> " << msg;
  }
  EXPECT_NE(error_of(load_experiment((dir_ / "nope.toml").string(), {})).find("no such"),
            std::string::npos);
}

// --- Live changes and the schedule: validated like the file, the error names the key.

TEST_F(ConfigTest, ScheduleIsSortedAndCarriesTheLiveSettings) {
  auto r = load_experiment(write("", R"(
[[schedule]]
time_s = 6.0
set = "controller.pid.kp = 2500"

[[schedule]]
time_s = 3.0
set = "load.base_n=1500"
)"),
                           {});
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->schedule.size(), 2u);
  EXPECT_EQ(r->schedule[0].time_s, 3.0);
  EXPECT_EQ(r->schedule[0].set, "load.base_n=1500");
  EXPECT_EQ(r->schedule[0].live.load.base_n, 1500.0);
  EXPECT_EQ(control::law_value(r->schedule[0].live.law_values, "pid", "kp"),
            control::law_value(r->control.law_values, "pid", "kp"));  // not yet
  // Each entry goes on top of the ones before it.
  EXPECT_EQ(r->schedule[1].live.load.base_n, 1500.0);
  EXPECT_EQ(control::law_value(r->schedule[1].live.law_values, "pid", "kp"), 2500.0);
  // The base configuration is unchanged; the resolved file repeats the schedule.
  EXPECT_EQ(r->plant.load.base_n, 1000.0);
  const auto p = dir_ / "resolved.toml";
  std::ofstream(p) << r->resolved_toml;
  auto again = load_experiment(p.string(), {});
  ASSERT_TRUE(again) << again.error().message;
  ASSERT_EQ(again->schedule.size(), 2u);
  EXPECT_EQ(again->schedule[1].set, "controller.pid.kp=2500");
  EXPECT_EQ(control::law_value(again->schedule[1].live.law_values, "pid", "kp"), 2500.0);
}

TEST_F(ConfigTest, BadScheduleEntriesNameTheirKey) {
  auto bad_value = load_experiment(
      write("", "\n[[schedule]]\ntime_s = 1.0\nset = \"controller.pid.kp=-5\"\n"), {});
  EXPECT_NE(error_of(bad_value).find("controller.pid.kp"), std::string::npos);
  EXPECT_NE(error_of(bad_value).find("[[schedule]]"), std::string::npos);
  auto not_live = load_experiment(
      write("", "\n[[schedule]]\ntime_s = 1.0\nset = \"experiment.period_s=0.002\"\n"), {});
  EXPECT_NE(error_of(not_live).find("cannot change during a run"), std::string::npos);
  auto no_time = load_experiment(write("", "\n[[schedule]]\nset = \"controller.pid.kp=5\"\n"), {});
  EXPECT_NE(error_of(no_time).find("schedule[0].time_s"), std::string::npos);
  auto negative = load_experiment(
      write("", "\n[[schedule]]\ntime_s = -1.0\nset = \"controller.pid.kp=5\"\n"), {});
  EXPECT_NE(error_of(negative).find("time_s"), std::string::npos);
  auto unknown = load_experiment(
      write("", "\n[[schedule]]\ntime_s = 1.0\nset = \"load.base_n=5\"\nat = 2\n"), {});
  EXPECT_NE(error_of(unknown).find("schedule[0].at"), std::string::npos);
  auto not_tables = load_experiment(write("[experiment]", "schedule = 3\n[experiment]"), {});
  EXPECT_NE(error_of(not_tables).find("[[schedule]]"), std::string::npos);
}

TEST_F(ConfigTest, LiveChangesAreCheckedOnTopOfTheOnesBefore) {
  auto cfg = load_experiment(write(), {});
  ASSERT_TRUE(cfg) << cfg.error().message;
  auto live = LiveConfig::from(*cfg);
  ASSERT_TRUE(live) << live.error().message;
  // Rejected, naming the key; nothing is kept.
  auto negative = live->check("controller.pid.kd=-1");
  ASSERT_FALSE(negative);
  EXPECT_NE(negative.error().message.find("controller.pid.kd"), std::string::npos);
  EXPECT_FALSE(live->check("controller.u_limit_ma=5.0"));  // not a live key
  EXPECT_FALSE(live->check("controller.law=\"fuzzy\""));   // no such law
  EXPECT_FALSE(live->check("controller.pid.kp"));
  EXPECT_FALSE(live->check("controller.backstepping.k=[1, 2, 3]"));
  EXPECT_FALSE(live->check("controller.reference={kind=\"sine\", amplitude=0.1, colour=3}"));
  EXPECT_TRUE(live->changes().empty());
  // A live change of law, to another of the rig's own.
  const auto law = live->check("controller.law=\"pid\"");
  ASSERT_TRUE(law) << law.error().message;
  EXPECT_EQ(law->law_mode, control::ControlMode::kPid);
  // Accepted: the reference as a whole table, the gains, the wire's noise on every channel,
  // a sensor fault.
  auto ref =
      live->check("controller.reference = {kind=\"sine\", amplitude=0.02, frequency_hz=1.0}");
  ASSERT_TRUE(ref) << ref.error().message;
  EXPECT_EQ(ref->reference.tones[0].amplitude, 0.02);
  live->commit("controller.reference = {kind=\"sine\", amplitude=0.02, frequency_hz=1.0}");
  auto noise = live->check("wire.noise_lsb=20");
  ASSERT_TRUE(noise) << noise.error().message;
  for (int i = 0; i < kSensorCount; ++i) EXPECT_EQ(noise->sensors.noise_lsb[i], 20.0);
  EXPECT_EQ(noise->command.noise_lsb[0], 20.0);
  EXPECT_EQ(noise->reference.tones[0].amplitude, 0.02);  // the change before stays
  live->commit("wire.noise_lsb=20");
  auto fault = live->check("wire.sensors.velocity.faults={nan_from_s=0.0}");
  ASSERT_TRUE(fault) << fault.error().message;
  EXPECT_EQ(fault->sensors.faults[kVelocity].nan_from_s, 0.0);
  EXPECT_EQ(fault->sensors.noise_lsb[kVelocity], 20.0);
  EXPECT_EQ(live->changes().back(), "wire.noise_lsb=20");
  EXPECT_TRUE(is_live_key("wire.sensors.position.faults.freeze_from_s"));
  EXPECT_FALSE(is_live_key("wire.sensors.position.eng_max"));
  EXPECT_FALSE(is_live_key("load..base_n"));
}

TEST_F(ConfigTest, DdsWireSettings) {
  auto ok = load_experiment(write(),
                            {"wire.kind=dds", "wire.dds.domain_id=7", "wire.dds.interface=\"eth1\"",
                             "wire.dds.peers=[\"192.168.1.20\"]"});
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(ok->wire.kind, WireKind::kDds);
  EXPECT_EQ(ok->wire.dds.domain_id, 7);
  EXPECT_EQ(ok->wire.dds.interface, "eth1");
  ASSERT_EQ(ok->wire.dds.peers.size(), 1u);
  EXPECT_TRUE(ok->wire.dds.quantize);
  EXPECT_TRUE(ok->wire.dds.playout);
  EXPECT_TRUE(ok->wire.dds.synchronized_clocks);
  const auto indep =
      load_experiment(write(), {"wire.dds.clocks=\"independent\"", "wire.dds.playout=false"});
  ASSERT_TRUE(indep.has_value()) << indep.error().message;
  EXPECT_FALSE(indep->wire.dds.synchronized_clocks);
  EXPECT_FALSE(indep->wire.dds.playout);
  EXPECT_NE(error_of(load_experiment(write(), {"wire.dds.clocks=\"ptp\""})).find("wire.dds.clocks"),
            std::string::npos);
  EXPECT_NE(error_of(load_experiment(write(), {"wire.kind=dds", "experiment.mode=lockstep"}))
                .find("wire.kind"),
            std::string::npos);
  EXPECT_NE(
      error_of(load_experiment(write(), {"wire.dds.domain_id=300"})).find("wire.dds.domain_id"),
      std::string::npos);
  EXPECT_NE(error_of(load_experiment(write(), {"wire.dds.peers=[1, 2]"})).find("wire.dds.peers"),
            std::string::npos);
  EXPECT_NE(error_of(load_experiment(write(), {"wire.dds.topic_prefix=\"rt/ehs-hil\""}))
                .find("wire.dds.topic_prefix"),
            std::string::npos);
  EXPECT_NE(error_of(load_experiment(write(), {"wire.dds.colour=1"})).find("wire.dds.colour"),
            std::string::npos);
}

// The rig's own laws are described like a law of its own: the loader, --set and the live
// changes serve their keys from the key tables, and backstepping's k = [...] is the array
// spelling of its k1..k4.
TEST_F(ConfigTest, TheRigsOwnLawsKeysComeFromTheirKeyTables) {
  const auto& laws = control::builtin_laws();
  ASSERT_EQ(laws.size(), 4u);
  for (const auto& d : laws) {
    control::LawDescription checked = d;
    checked.create = [](const control::LawContext&) -> control::Law* { return nullptr; };
    checked.destroy = [](control::Law*) {};
    EXPECT_TRUE(control::check_description(checked, d.name)) << d.name;
  }
  const auto value = [](const ExperimentSettings& e, const char* law, const char* key) {
    return control::law_value(e.control.law_values, law, key);
  };
  // adaptive.toml writes k = [160, 160, 320, 320]; a k2 of its own wins over its element.
  auto r = load_experiment(write(), {"controller.backstepping.k2=90", "controller.pid.ki=0.5"});
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(value(*r, "backstepping", "k1"), 160.0);
  EXPECT_EQ(value(*r, "backstepping", "k2"), 90.0);
  EXPECT_EQ(value(*r, "backstepping", "k4"), 320.0);
  EXPECT_EQ(value(*r, "pid", "ki"), 0.5);
  EXPECT_EQ(value(*r, "pid", "kd"), 10.0);  // the key's initial value (Table 3)
  EXPECT_TRUE(std::isnan(value(*r, "pid", "k1")));
  // A range error names the key as the file spells it, and the key table's range and help.
  auto msg = error_of(load_experiment(write(), {"controller.backstepping.k=[80, 0, 160, 160]"}));
  EXPECT_NE(msg.find("key 'controller.backstepping.k': k2 must be in [1e-06, 1e+09]"),
            std::string::npos)
      << msg;
  msg = error_of(load_experiment(write(), {"controller.backstepping.k3=-1"}));
  EXPECT_NE(msg.find("key 'controller.backstepping.k3': must be in"), std::string::npos) << msg;
  msg = error_of(load_experiment(write(), {"controller.backstepping.k5=1"}));
  EXPECT_NE(msg.find("unknown key 'controller.backstepping.k5'"), std::string::npos) << msg;
  // Live: every live key of every law, one element of the array too; a key that is not live
  // (the derivative filter) is refused with the list of those that are.
  auto live = LiveConfig::from(*r);
  ASSERT_TRUE(live) << live.error().message;
  auto k3 = live->check("controller.backstepping.k3=400");
  ASSERT_TRUE(k3) << k3.error().message;
  EXPECT_EQ(k3->law_values[control::slot_of(control::ControlMode::kBackstepping)][2], 400.0);
  EXPECT_EQ(k3->law_values[control::slot_of(control::ControlMode::kBackstepping)][1], 90.0);
  auto filter = live->check("controller.pid.derivative_filter_s=0.01");
  ASSERT_FALSE(filter);
  EXPECT_NE(filter.error().message.find("controller.pid.kd, controller.backstepping.k1"),
            std::string::npos)
      << filter.error().message;
}
