// The signal table ([[signals]], docs/signals.md) as the loader reads it: its defaults, its
// routes on the plant's side and every mistake refused by file, line and key.
#include "config_test_fixture.hpp"

using namespace hil;
using namespace hil::rig;
using namespace hil::testing;

namespace {
// A [[signals]] entry.
std::string signal_entry(const std::string& name, const std::string& direction,
                         const std::string& more = "") {
  return "\n[[signals]]\nname = \"" + name + "\"\ndirection = \"" + direction + "\"\n" + more;
}
// The paper's table, written out, with `extra` sensors after its five.
std::string paper_table(const std::string& extra = "") {
  std::string t;
  for (const char* n : kSensorNames) t += signal_entry(n, "sensor");
  return t + extra + signal_entry("valve_current", "command");
}
}  // namespace

// The signal table: without [[signals]] the paper's five sensors and the valve; with it, any
// order and more sensors (a plant output, a constant), each routed on the plant's side.
TEST_F(ConfigTest, TheSignalTableGivesTheWiresChannelsAndTheirSources) {
  auto paper = load_experiment(write(), {});
  ASSERT_TRUE(paper) << paper.error().message;
  ASSERT_EQ(paper->wire.sensors.size(), 5u);
  ASSERT_EQ(paper->wire.command.size(), 1u);
  EXPECT_EQ(paper->wire.command[0].name, "valve_current");
  ASSERT_EQ(paper->plant.sensor_routes.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(paper->wire.sensors[i].name, kSensorNames[i]);
    EXPECT_EQ(paper->plant.sensor_routes[i].kind, plant::SensorRoute::Kind::kOutput);
    EXPECT_EQ(paper->plant.sensor_routes[i].index, i);
  }
  // The resolved file writes the table out and loads again to the same.
  const auto again_path = dir_ / "again.toml";
  std::ofstream(again_path) << paper->resolved_toml;
  auto again = load_experiment(again_path.string(), {});
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(again->wire.sensors.size(), 5u);

  const std::string extra =
      signal_entry("supply_pressure", "sensor",
                   "unit = \"Pa\"\nspan = [0.0, 3.0e7]\nconstant = 2.1e7\n") +
      signal_entry("force_again", "sensor", "unit = \"N\"\nsource = \"load_force\"\n");
  auto table = load_experiment(
      write("", paper_table(extra) + "\n[wire.sensors.supply_pressure]\nnoise_lsb = 3.0\n"), {});
  ASSERT_TRUE(table) << table.error().message;
  ASSERT_EQ(table->wire.sensors.size(), 7u);
  const auto& sp = table->wire.sensors[5];
  EXPECT_EQ(sp.name, "supply_pressure");
  EXPECT_EQ(sp.unit, "Pa");
  EXPECT_EQ(sp.eng_max, 3.0e7);
  EXPECT_EQ(sp.noise_lsb, 3.0);
  EXPECT_EQ(sp.channel, 5);  // the card's channel in table order
  EXPECT_EQ(table->plant.sensor_routes[5].kind, plant::SensorRoute::Kind::kConstant);
  EXPECT_EQ(table->plant.sensor_routes[5].constant, 2.1e7);
  EXPECT_EQ(table->plant.sensor_routes[6].kind, plant::SensorRoute::Kind::kOutput);
  EXPECT_EQ(table->plant.sensor_routes[6].index, 4u);
}

// Each mistake in a table is refused before anything starts, naming the file, line and key.
TEST_F(ConfigTest, ASignalTablesMistakesAreRefusedByKey) {
  const std::string more_units = "unit = \"Pa\"\nspan = [0.0, 1.0e7]\n";
  std::string too_many;
  for (int i = 0; i < 28; ++i) {
    too_many +=
        signal_entry("extra_" + std::to_string(i), "sensor", more_units + "constant = 1.0\n");
  }
  const std::vector<std::pair<std::string, std::string>> cases = {
      {paper_table(signal_entry("position", "sensor")),
       "signals[5].name': signal 'position' is named twice"},
      {paper_table(signal_entry("p_a", "both", more_units)),
       "signals[5].direction': 'both' is not \"sensor\" or \"command\""},
      {paper_table(signal_entry("p_a", "sensor", "constant = 1.0\n")), "signals[5].unit': missing"},
      {paper_table(signal_entry("Pa", "sensor", more_units)),
       "'Pa' is not a lower-case identifier"},
      {paper_table(signal_entry("seq", "sensor", more_units + "constant = 1.0\n")),
       "signals[5].name': 'seq' is reserved (controller.csv's sensor_seq)"},
      {paper_table(signal_entry("p_a", "sensor", more_units + "source = \"p_a_pa\"\n")),
       "signals[5].source': 'p_a_pa' is not an output of the cylinder (its outputs: position,"},
      {paper_table(
           signal_entry("p_a", "sensor", "unit = \"Pa\"\nspan = [1.0, 1.0]\nconstant = 1.0\n")),
       "wire.sensors.p_a.eng_max"},
      {paper_table(signal_entry("p_a", "sensor", more_units + "constant = 1.0\n")) +
           "\n[wire.sensors.p_a]\nnoise_lsb = -2.0\n",
       "wire.sensors.p_a.noise_lsb"},
      {paper_table(signal_entry("p_a", "sensor", more_units + "constant = 1.0\n")) +
           "\n[wire.sensors.p_a]\nchannel = 2\n",
       "wire.sensors.p_a.channel': card channel 2 already carries 'load_pressure'"},
      {paper_table(too_many), "33 sensor signals; the wire carries at most 32"},
      {paper_table(too_many.substr(0, too_many.find("\n[[signals]]\nname = \"extra_25\""))),
       "25 sensor signals beyond the paper's five; controller.csv records at most 24"},
      {paper_table() + signal_entry("valve_2", "command", "unit = \"mA\"\n"),
       "signals[6].sink': 'valve_2' is not an input of the cylinder (its input: valve_current)"},
      {paper_table() +
           signal_entry("valve_2", "command", "unit = \"mA\"\nsink = \"valve_current\"\n"),
       "signals[6].sink': a second command drives the valve current"},
      {[] {
         std::string t;
         for (const char* n : kSensorNames) t += signal_entry(n, "sensor");
         return t;
       }(),
       "no command drives the cylinder's valve_current"},
  };
  for (const auto& [table, expect] : cases) {
    const auto msg = error_of(load_experiment(write("", table), {}));
    EXPECT_NE(msg.find(expect), std::string::npos) << expect << "\n -> " << msg;
    EXPECT_NE(msg.find("exp.toml:"), std::string::npos) << msg;  // the file and its line
  }
}

// An FMU plant gives any of its variables to a sensor signal by name: read as a recorded
// variable (joining plant.fmu.record where it is not there yet).
TEST_F(ConfigTest, AnFmuPlantsVariablesBecomeSensorSignalsByName) {
  std::ifstream in(kSource + "/config/experiments/fmu_single_rod.toml");
  std::string text(std::istreambuf_iterator<char>(in), {});
  const auto absolute = [&](const std::string& from) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(),
                 (fs::path(kSource) / "config/experiments" / from).lexically_normal().string());
  };
  absolute("../plant/table1.toml");
  absolute("../../build/fmus/single_rod_cylinder.fmu");
  const std::string units = "unit = \"Pa\"\nspan = [0.0, 5.0e7]\n";
  text += paper_table(signal_entry("p_b", "sensor", units + "source = \"p_b_pa\"\n") +
                      signal_entry("x_again", "sensor", "unit = \"m\"\nsource = \"x1_m\"\n"));
  const auto path = dir_ / "single_rod.toml";
  std::ofstream(path) << text;
  auto r = load_experiment(path.string(), {}, Resolve::kPlant);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_EQ(r->plant.sensor_routes.size(), 7u);
  EXPECT_EQ(r->plant.sensor_routes[5].kind, plant::SensorRoute::Kind::kRecorded);
  EXPECT_EQ(r->plant.sensor_routes[5].index, 1u);  // record = ["p_a_pa", "p_b_pa"]
  EXPECT_EQ(r->plant.sensor_routes[6].kind, plant::SensorRoute::Kind::kRecorded);
  ASSERT_EQ(r->plant.fmu.record.size(), 3u);
  EXPECT_EQ(r->plant.fmu.record[2], "x1_m");
  // A name the FMU does not have is refused by the mapping, naming the variable.
  std::string bad = text;
  bad.replace(bad.find("source = \"p_b_pa\""), 17, "source = \"p_c_pa\"");
  std::ofstream(path) << bad;
  const auto msg = error_of(load_experiment(path.string(), {}, Resolve::kPlant));
  EXPECT_NE(msg.find("p_c_pa"), std::string::npos) << msg;
}
