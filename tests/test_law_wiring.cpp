// A law's signals resolved against the signal table (controller/law_wiring.hpp, law ABI
// version 2): by name and unit, each refusal naming the law, the signal and what the table has;
// the model asked only of a law that uses it.
#include <gtest/gtest.h>

#include "config_test_fixture.hpp"
#include "controller/law_library.hpp"
#include "controller/law_wiring.hpp"

using namespace hil;
using namespace hil::control;
using namespace hil::testing;

namespace {

std::vector<TableSignal> paper_sensors() {
  return {{"position", "m", -0.25, 0.25},     {"velocity", "m/s", -2, 2},
          {"load_pressure", "Pa", -5e7, 5e7}, {"spool_position", "m", -3e-4, 3e-4},
          {"load_force", "N", -5e3, 5e3},     {"p_a", "Pa", -1e7, 3e7}};
}
const std::vector<TableSignal> kValve = {{"valve_current", "mA", -12, 12}};

LawDescription law_reading(std::span<const SignalClaim> reads,
                           std::span<const SignalClaim> writes = {}) {
  LawDescription d;
  d.name = "my_law";
  d.needs.reads = reads;
  d.needs.writes = writes;
  return d;
}

// Removes [wire.sensors.<name>] and its keys (up to the next section) from an experiment.
std::string without_wire_section(std::string text, const std::string& name) {
  const std::string head = "[wire.sensors." + name + "]";
  const auto at = text.find(head);
  if (at == std::string::npos) return text;
  const auto next = text.find("\n[", at + head.size());
  text.erase(at, next == std::string::npos ? std::string::npos : next + 1 - at);
  return text;
}

}  // namespace

TEST(LawWiring, ALawThatNamesNoSignalsReadsThePapersFiveAndWritesTheValve) {
  const LawDescription d = law_reading({});
  auto w = wire_law(d, paper_sensors(), kValve, 10.0);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_EQ(w->read_count, 5);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(w->reads[i], i);
  ASSERT_EQ(w->write_count, 1);
  EXPECT_EQ(w->range[0].min, -10.0);  // the valve saturates at u_limit_ma, not its span
  EXPECT_EQ(w->range[0].max, 10.0);
}

TEST(LawWiring, DeclaredSignalsResolveInDeclaredOrderWithTheirSpans) {
  static constexpr SignalClaim kReads[] = {{"p_a", "Pa"}, {"position", "m"}};
  static constexpr SignalClaim kWrites[] = {{"stroke_command", "m"}};
  const std::vector<TableSignal> commands = {{"valve_current", "mA", -12, 12},
                                             {"stroke_command", "m", -0.1, 0.2}};
  auto w = wire_law(law_reading(kReads, kWrites), paper_sensors(), commands, 10.0);
  ASSERT_TRUE(w) << w.error().message;
  ASSERT_EQ(w->read_count, 2);
  EXPECT_EQ(w->reads[0], 5);
  EXPECT_EQ(w->reads[1], 0);
  ASSERT_EQ(w->write_count, 1);
  EXPECT_EQ(w->writes[0], 1);
  EXPECT_EQ(w->range[0].min, -0.1);  // a command other than the valve: its span
  EXPECT_EQ(w->range[0].max, 0.2);
}

TEST(LawWiring, AMissingSignalOrAnotherUnitIsRefusedNamingLawSignalAndTable) {
  static constexpr SignalClaim kMissing[] = {{"p_b", "Pa"}};
  auto a = wire_law(law_reading(kMissing), paper_sensors(), kValve, 10.0);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().message.find("law 'my_law' reads sensor 'p_b' [Pa], which the signal table "
                                   "does not have (its sensors: position [m], velocity [m/s]"),
            std::string::npos)
      << a.error().message;
  static constexpr SignalClaim kKilo[] = {{"p_a", "kPa"}};
  auto b = wire_law(law_reading(kKilo), paper_sensors(), kValve, 10.0);
  ASSERT_FALSE(b);
  EXPECT_NE(b.error().message.find("reads sensor 'p_a' in [kPa]; the signal table's 'p_a' is in "
                                   "[Pa]"),
            std::string::npos)
      << b.error().message;
  static constexpr SignalClaim kWrites[] = {{"valve_current", "A"}};
  auto c = wire_law(law_reading({}, kWrites), paper_sensors(), kValve, 10.0);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("writes command 'valve_current' in [A]"), std::string::npos)
      << c.error().message;
}

TEST(LawWiring, MalformedClaimsAreRefused) {
  static constexpr SignalClaim kTwice[] = {{"p_a", "Pa"}, {"p_a", "Pa"}};
  static constexpr SignalClaim kBadName[] = {{"P-A", "Pa"}};
  static constexpr SignalClaim kNoUnit[] = {{"p_a", nullptr}};
  EXPECT_NE(check_claims(law_reading(kTwice)).error().message.find("'p_a' declared twice"),
            std::string::npos);
  EXPECT_NE(check_claims(law_reading(kBadName)).error().message.find("not a lower-case signal"),
            std::string::npos);
  EXPECT_NE(check_claims(law_reading(kNoUnit)).error().message.find("has no unit"),
            std::string::npos);
  static constexpr SignalClaim kPaperAgain[] = {{"position", "m"}};
  EXPECT_TRUE(check_claims(law_reading(kPaperAgain)));
}

// The loader resolves the configured law against the file's table: the adaptive law (and its
// identifier) on a table without the velocity sensor is refused by file, line and key.
TEST_F(ConfigTest, TheRigsLawsOnATableWithoutThePapersFiveAreRefusedByName) {
  std::string table;
  for (const char* n : {"position", "load_pressure", "spool_position", "load_force"}) {
    table += "\n[[signals]]\nname = \"" + std::string(n) + "\"\ndirection = \"sensor\"\n";
  }
  table += "\n[[signals]]\nname = \"valve_current\"\ndirection = \"command\"\n";
  base_ = without_wire_section(base_, "velocity");
  const auto msg = error_of(load_experiment(write("", table), {}));
  EXPECT_NE(msg.find("exp.toml:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("controller.law 'adaptive': law 'adaptive' reads sensor 'velocity'"),
            std::string::npos)
      << msg;
  // Another unit for a signal the law reads: refused, naming both units.
  const auto unit = error_of(load_experiment(
      write("", table + "\n[[signals]]\nname = \"velocity\"\ndirection = \"sensor\"\n"
                        "unit = \"mm/s\"\nspan = [-2000.0, 2000.0]\n"),
      {}));
  EXPECT_NE(unit.find("'velocity' in [m/s]; the signal table's 'velocity' is in [mm/s]"),
            std::string::npos)
      << unit;
}

// controller.theta_initial is asked of a law that uses the model or the identifier, not of PID.
TEST_F(ConfigTest, TheModelIsAskedOnlyOfALawThatUsesIt) {
  const auto at = base_.find("[controller.theta_initial]");
  ASSERT_NE(at, std::string::npos);
  const auto end = base_.find("\n[", at + 1);
  base_.erase(at, end == std::string::npos ? std::string::npos : end + 1 - at);
  const auto msg = error_of(load_experiment(write(), {}));
  EXPECT_NE(msg.find("theta_initial': missing (required by controller.law 'adaptive')"),
            std::string::npos)
      << msg;
  auto pid = load_experiment(write(), {"controller.law=pid"});
  ASSERT_TRUE(pid) << pid.error().message;
  EXPECT_FALSE(pid->control.identification.model_given);
  EXPECT_FALSE(load_experiment(write(), {"controller.law=backstepping"}));
}

// A string key (a text, or a path resolved against the experiment file) is set before the run
// only: a description that makes one live or an integer is refused.
TEST(LawWiring, AStringKeyIsNeitherLiveNorAnInteger) {
  static constexpr LawKey kLive[] = {
      {"table_file", 0.0, 0.0, 0.0, true, false, "a data file", KeyKind::kPath}};
  static constexpr LawKey kFine[] = {
      {"table_file", 0.0, 0.0, 0.0, false, false, "a data file", KeyKind::kPath},
      {"label", 0.0, 0.0, 0.0, false, false, "a name", KeyKind::kText}};
  LawDescription d;
  d.name = "my_law";
  d.summary = "";
  d.create = [](const LawContext&) -> Law* { return nullptr; };
  d.destroy = [](Law*) {};
  d.keys = kLive;
  const auto refused = check_description(d, "lib");
  ASSERT_FALSE(refused);
  EXPECT_NE(
      refused.error().message.find("'table_file': a string key is neither live nor an integer"),
      std::string::npos)
      << refused.error().message;
  d.keys = kFine;
  EXPECT_TRUE(check_description(d, "lib"));
}
