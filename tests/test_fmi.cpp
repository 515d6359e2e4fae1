// FMI 2.0: the model description parser, the archive and the loader's refusals (each bad FMU
// refused with a message naming what is wrong), the mapping's checks, and the FMU of the rig's
// cylinder stepping bit for bit as the built-in plant does; the PID FMU as the built-in PID.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <zip.h>

#include "control_fmu/fmu_law.hpp"
#include "controller/pid.hpp"
#include "fmi/fmu.hpp"
#include "plant_fmu/fmu_plant.hpp"
#include "plant_sim/plant_simulator.hpp"

using namespace hil;
namespace fs = std::filesystem;

namespace {

const std::string kFmus = std::string(HIL_BIN_DIR) + "/../fmus";
const std::string kCylinder = kFmus + "/ehs_cylinder.fmu";

class TempDir {
 public:
  TempDir() {
    std::string t = (fs::temp_directory_path() / "hil_fmi_XXXXXX").string();
    dir_ = mkdtemp(t.data());
  }
  ~TempDir() { fs::remove_all(dir_); }
  [[nodiscard]] std::string operator/(const std::string& f) const { return dir_ + "/" + f; }

 private:
  std::string dir_;
};

std::map<std::string, std::string> entries_of(const std::string& path) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  std::map<std::string, std::string> out;
  if (z == nullptr) return out;
  for (zip_int64_t i = 0; i < zip_get_num_entries(z, 0); ++i) {
    zip_stat_t st;
    zip_stat_index(z, static_cast<zip_uint64_t>(i), 0, &st);
    std::string bytes(st.size, '\0');
    zip_file_t* f = zip_fopen_index(z, static_cast<zip_uint64_t>(i), 0);
    if (st.size > 0) zip_fread(f, bytes.data(), st.size);
    zip_fclose(f);
    out[st.name] = bytes;
  }
  zip_discard(z);
  return out;
}

void write_zip(const std::string& path, const std::map<std::string, std::string>& entries) {
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err);
  ASSERT_NE(z, nullptr);
  for (const auto& [name, bytes] : entries) {
    if (!name.empty() && name.back() == '/') {
      zip_dir_add(z, name.c_str(), 0);
      continue;
    }
    // zip_close reads the buffer: the map outlives it.
    zip_source_t* s = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
    ASSERT_GE(zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE), 0);
  }
  ASSERT_EQ(zip_close(z), 0);
}

// The cylinder's FMU with its entries changed by edit (an entry set to nullopt is removed).
std::string edited_cylinder(const TempDir& tmp, const std::string& name,
                            const std::function<void(std::map<std::string, std::string>&)>& edit) {
  auto e = entries_of(kCylinder);
  edit(e);
  const std::string path = tmp / name;
  write_zip(path, e);
  return path;
}

void replace(std::string& s, const std::string& from, const std::string& to) {
  const auto i = s.find(from);
  ASSERT_NE(i, std::string::npos) << from;
  s.replace(i, from.size(), to);
}

std::string open_error(const std::string& path) {
  auto f = fmi::Fmu::open(path);
  if (f) {
    auto in = fmi::FmuInstance::create(*f, "test");
    return in ? std::string() : in.error().message;
  }
  return f.error().message;
}

plant::RigPlantSide rig_side() {
  plant::RigPlantSide r;
  r.period_s = 1e-3;
  return r;
}

}  // namespace

TEST(ModelDescription, ReadsTheCylindersVariables) {
  auto md = fmi::read_model_description(kCylinder);
  ASSERT_TRUE(md) << md.error().message;
  EXPECT_EQ(md->fmi_version, "2.0");
  EXPECT_EQ(md->model_identifier, "ehs_cylinder");
  EXPECT_TRUE(md->co_simulation);
  const fmi::Variable* u = md->find("valve_current_ma");
  ASSERT_NE(u, nullptr);
  EXPECT_EQ(u->causality, fmi::Causality::kInput);
  EXPECT_EQ(md->find("start_held")->type, fmi::VarType::kBoolean);
  EXPECT_EQ(md->find("substeps")->type, fmi::VarType::kInteger);
  EXPECT_EQ(md->find("theta31")->causality, fmi::Causality::kCalculatedParameter);
  EXPECT_EQ(md->find("bulk_modulus_pa")->start.value_or(""), "1700000000");
  EXPECT_EQ(md->find("nothing"), nullptr);
}

TEST(ModelDescription, RefusesWhatTheRigCannotRun) {
  const std::string head = "<?xml version=\"1.0\"?>";
  const auto err = [](const std::string& xml) {
    auto md = fmi::parse_model_description(xml, "md.xml");
    return md ? std::string() : md.error().message;
  };
  EXPECT_NE(err(head + "<fmiModelDescription fmiVersion=\"1.0\" guid=\"g\"><CoSimulation "
                       "modelIdentifier=\"m\"/></fmiModelDescription>")
                .find("FMI version '1.0'"),
            std::string::npos);
  EXPECT_NE(err(head + "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><ModelExchange "
                       "modelIdentifier=\"m\"/></fmiModelDescription>")
                .find("model exchange only"),
            std::string::npos);
  EXPECT_NE(err(head + "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><CoSimulation "
                       "modelIdentifier=\"../evil\"/></fmiModelDescription>")
                .find("modelIdentifier"),
            std::string::npos);
  EXPECT_NE(
      err(head + "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\">").find("not well-formed"),
      std::string::npos);
  EXPECT_NE(err(head + "<other/>").find("not fmiModelDescription"), std::string::npos);
  EXPECT_NE(err(head + "<fmiModelDescription fmiVersion=\"2.0\"/>").find("no guid"),
            std::string::npos);
  const std::string two = head +
                          "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><CoSimulation "
                          "modelIdentifier=\"m\"/><ModelVariables>"
                          "<ScalarVariable name=\"a\" valueReference=\"1\"><Real/></ScalarVariable>"
                          "<ScalarVariable name=\"a\" valueReference=\"2\"><Real/></ScalarVariable>"
                          "</ModelVariables></fmiModelDescription>";
  EXPECT_NE(err(two).find("variable 'a' twice"), std::string::npos);
  // DefaultExperiment stepSize: the step the model was built for, read when given.
  const std::string with_step = head +
                                "<fmiModelDescription fmiVersion=\"2.0\" guid=\"g\"><CoSimulation "
                                "modelIdentifier=\"m\"/><DefaultExperiment startTime=\"0\" "
                                "stepSize=\"1e-2\"/></fmiModelDescription>";
  auto stepped = fmi::parse_model_description(with_step, "md.xml");
  ASSERT_TRUE(stepped) << stepped.error().message;
  EXPECT_EQ(stepped->default_step_size_s.value_or(0.0), 0.01);
  std::string bad_step = with_step;
  replace(bad_step, "stepSize=\"1e-2\"", "stepSize=\"-1\"");
  EXPECT_NE(err(bad_step).find("DefaultExperiment stepSize '-1' is not a positive number"),
            std::string::npos);
  std::string bad_vr = two;
  replace(bad_vr, "valueReference=\"2\"", "valueReference=\"-2\"");
  EXPECT_NE(err(bad_vr).find("not an unsigned int"), std::string::npos);
}

TEST(FmuArchive, BadFmusAreRefusedNamingWhatIsWrong) {
  TempDir tmp;
  { std::ofstream(tmp / "text.fmu") << "not a zip archive at all"; }
  EXPECT_NE(open_error(tmp / "text.fmu").find("not a zip archive"), std::string::npos);
  EXPECT_NE(open_error(tmp / "absent.fmu").find("no such file"), std::string::npos);
  fs::create_directories(tmp / "unpacked.fmu");
  EXPECT_NE(open_error(tmp / "unpacked.fmu").find("is a directory, not an .fmu archive"),
            std::string::npos)
      << open_error(tmp / "unpacked.fmu");
  const auto without =
      edited_cylinder(tmp, "no_md.fmu", [](auto& e) { e.erase("modelDescription.xml"); });
  EXPECT_NE(open_error(without).find("no modelDescription.xml"), std::string::npos);
  const auto fmi1 = edited_cylinder(tmp, "fmi1.fmu", [](auto& e) {
    replace(e["modelDescription.xml"], "fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
  });
  EXPECT_NE(open_error(fmi1).find("FMI version '1.0'"), std::string::npos);
  const auto me = edited_cylinder(tmp, "me.fmu", [](auto& e) {
    replace(e["modelDescription.xml"], "<CoSimulation", "<ModelExchange");
  });
  EXPECT_NE(open_error(me).find("model exchange only"), std::string::npos);
  const auto no_binary = edited_cylinder(
      tmp, "no_binary.fmu", [](auto& e) { e.erase("binaries/linux64/ehs_cylinder.so"); });
  const std::string nb = open_error(no_binary);
  EXPECT_NE(nb.find("no binaries/linux64/ehs_cylinder.so"), std::string::npos) << nb;
  EXPECT_NE(nb.find("binaries for: linux64"), std::string::npos) << nb;
  const std::string missing = open_error(kFmus + "/test/hidden_do_step.fmu");
  EXPECT_NE(missing.find("lacks the FMI 2.0 function(s) fmi2DoStep"), std::string::npos) << missing;
  const auto guid = edited_cylinder(tmp, "guid.fmu", [](auto& e) {
    std::string& md = e["modelDescription.xml"];
    const auto i = md.find("guid=\"{") + 7;
    md[i] = md[i] == '0' ? '1' : '0';
  });
  const std::string g = open_error(guid);
  EXPECT_NE(g.find("fmi2Instantiate refused"), std::string::npos) << g;
  EXPECT_NE(g.find("GUID mismatch"), std::string::npos) << g;  // the FMU's own log, carried
  const auto slip = edited_cylinder(tmp, "slip.fmu", [](auto& e) { e["../outside.txt"] = "x"; });
  EXPECT_NE(open_error(slip).find("would unpack outside its folder"), std::string::npos);
  EXPECT_FALSE(fs::exists(tmp / "../outside.txt"));
  EXPECT_EQ(open_error(kCylinder), "");
  // A GUID the configuration pins, and the FMU has another.
  plant::FmuPlantSettings pinned;
  pinned.path = kCylinder;
  pinned.guid = "{00000000-0000-0000-0000-000000000000}";
  auto p = plant::FmuPlant::create(pinned, rig_side());
  ASSERT_FALSE(p);
  EXPECT_NE(p.error().message.find("key 'plant.fmu.guid': the FMU"), std::string::npos);
  pinned.guid = fmi::read_model_description(kCylinder)->guid;
  EXPECT_TRUE(plant::FmuPlant::create(pinned, rig_side()));
}

TEST(FmuMapping, NamesTheKeyAndTheVariable) {
  auto md = *fmi::read_model_description(kCylinder);
  const auto err = [&](const plant::FmuPlantSettings& s) {
    auto m = plant::map_fmu(md, s, rig_side());
    return m ? std::string() : m.error().message;
  };
  plant::FmuPlantSettings s;
  EXPECT_EQ(err(s), "");
  auto unknown = s;
  unknown.outputs[0] = "x_one";
  EXPECT_EQ(err(unknown),
            "key 'plant.fmu.outputs.position': the FMU 'ehs_cylinder' has no Real output 'x_one' "
            "(its Real outputs: x1_m, x2_m_s, x3_pa, x4_m)");
  // An FMU without inputs (as the Reference-FMUs' Dahlquist): the default name of the valve's
  // input is not what to report, but that there is no Real input at all.
  fmi::ModelDescription no_inputs = md;
  std::erase_if(no_inputs.variables,
                [](const fmi::Variable& v) { return v.causality == fmi::Causality::kInput; });
  auto none = plant::map_fmu(no_inputs, s, rig_side());
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().message,
            "key 'plant.fmu.valve_current': the FMU 'ehs_cylinder' has no Real input "
            "'valve_current_ma' (it has no Real input at all)");
  auto type = s;
  type.parameters.emplace_back("start_held", 0.5);
  EXPECT_EQ(err(type),
            "key 'plant.fmu.parameters.start_held': variable 'start_held' is Boolean; the value "
            "is a number");
  auto output = s;
  output.parameters.emplace_back("x1_m", 0.1);
  EXPECT_NE(err(output).find("is output, not a parameter or an input"), std::string::npos);
  auto input_as_output = s;
  input_as_output.outputs[1] = "valve_current_ma";
  EXPECT_NE(err(input_as_output).find("is input, not an output"), std::string::npos);
  auto both = s;
  both.rig_parameters = true;
  both.load_force = "load_force_n";
  EXPECT_NE(err(both).find("plant.fmu.load_force"), std::string::npos);
  auto change = rig_side();
  change.changes.push_back({1.0, "substeps", 2.0});
  auto m = plant::map_fmu(md, s, change);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().message.find("'substeps' is not a tunable Real parameter"),
            std::string::npos);
  s.parameters.emplace_back("substeps", 2LL);         // an integer for an Integer
  s.parameters.emplace_back("bulk_modulus_pa", 1LL);  // and for a Real
  EXPECT_EQ(err(s), "");
}

namespace {

// The built-in plant and the cylinder's FMU side by side on the same inputs.
void expect_identical(const plant::RigPlantSide& rig, plant::FmuPlantSettings s, int steps) {
  auto sim = *plant::PlantSimulator::create(rig.params, rig.limits, rig.load, rig.changes,
                                            rig.period_s, rig.substeps);
  if (rig.initial_position_m) {
    sim.set_state(
        sim.model().held_equilibrium(*rig.initial_position_m, rig.load.force_n(0.0), nullptr));
  }
  s.path = kCylinder;
  auto fmu = plant::FmuPlant::create(s, rig);
  ASSERT_TRUE(fmu) << fmu.error().message;
  for (int k = 0; k < steps; ++k) {
    const double u = 6.0 * std::sin(0.013 * k) + 2.0 * std::sin(0.071 * k);
    for (int i = 0; i < 4; ++i) ASSERT_EQ((*fmu)->state()[i], sim.state()[i]) << "k " << k;
    ASSERT_EQ((*fmu)->load_force_n(), sim.load_force_n());
    for (int i = 0; i < kThetaCount; ++i) ASSERT_EQ((*fmu)->theta_true()[i], sim.theta_true()[i]);
    ASSERT_EQ((*fmu)->changes_applied(), sim.changes_applied());
    sim.advance(u);
    (*fmu)->advance(u);
  }
  EXPECT_FALSE((*fmu)->failed());
  EXPECT_EQ((*fmu)->step_timing().steps, static_cast<std::uint64_t>(steps));
}

}  // namespace

TEST(CylinderFmu, StepsBitForBitAsTheBuiltInPlant) {
  // Table 1 and a constant load through the FMU's load input.
  plant::FmuPlantSettings by_input;
  by_input.load_force = "load_force_n";
  expect_identical(rig_side(), by_input, 3000);
  // The rig's parameters by name: a sine and a step load, end stops, substeps, a held start
  // and a scheduled change of the bulk modulus (a tunable parameter).
  plant::RigPlantSide rig = rig_side();
  rig.load = {800.0, 400.0, 2.0, 300.0, 1.2};
  rig.limits.end_stops = true;
  rig.limits.stroke_m = 0.1;
  rig.substeps = 3;
  rig.initial_position_m = 0.01;
  rig.changes.push_back({1.5, "bulk_modulus_pa", 0.8});
  rig.params.load_mass_kg = 150.0;
  plant::FmuPlantSettings named;
  named.rig_parameters = true;
  expect_identical(rig, named, 3000);
}

// An FMU built for a larger step than the plant period (as the Reference-FMUs' VanDerPol, 10 ms)
// moves its outputs only every few periods: said once as an event and in the summary.
TEST(CylinderFmu, AStepSizeLargerThanThePlantPeriodIsAWarning) {
  TempDir tmp;
  plant::FmuPlantSettings s;
  s.path = kCylinder;
  auto same = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(same) << same.error().message;
  EXPECT_STREQ((*same)->step_size_warning(), "");  // 1 ms for a plant of 1 ms
  s.path = edited_cylinder(tmp, "slow.fmu", [](auto& e) {
    replace(e["modelDescription.xml"], "stepSize=\"0.001\"", "stepSize=\"0.01\"");
  });
  auto slow = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(slow) << slow.error().message;
  EXPECT_STREQ((*slow)->step_size_warning(),
               "the FMU's DefaultExperiment stepSize 0.01 s is larger than the plant period "
               "0.001 s: an FMU with a fixed internal step moves its outputs only every 0.01 s");
  plant::PlantMessage m;
  ASSERT_TRUE((*slow)->take_message(m));
  EXPECT_FALSE(m.error);
  EXPECT_STREQ(m.text, "FMU stepSize 0.01 s > plant period 0.001 s: outputs move every 0.01 s");
  EXPECT_FALSE((*slow)->take_message(m));  // once
}

TEST(CylinderFmu, AFailedStepLeavesThePlantFailedWithTheFmusMessages) {
  plant::FmuPlantSettings s;
  s.path = kFmus + "/test/faulty_plant.fmu";
  s.parameters = {{"error_at_s", 0.05}, {"warn_at_s", 0.02}};
  auto fmu = plant::FmuPlant::create(s, rig_side());
  ASSERT_TRUE(fmu) << fmu.error().message;
  plant::FmuPlant& p = **fmu;
  std::vector<std::string> messages;
  int k = 0;
  for (; k < 100 && !p.failed(); ++k) {
    p.advance(1.0);
    for (plant::PlantMessage m; p.take_message(m);) messages.emplace_back(m.text);
  }
  EXPECT_EQ(k, 51);  // steps from t = 0 .. 0.049 succeed; the one from 0.050 fails
  EXPECT_NEAR(p.time_s(), 0.05, 1e-12);
  EXPECT_EQ(p.warnings(), 1u);
  EXPECT_NE(std::string(p.failure()).find("FMU fmi2DoStep returned fmi2Error at t = 0.050000 s"),
            std::string::npos)
      << p.failure();
  ASSERT_EQ(messages.size(), 2u);
  EXPECT_NE(messages[0].find("a warning on purpose"), std::string::npos);
  EXPECT_NE(messages[1].find("the model failed on purpose"), std::string::npos);
  const double x = p.state()[0];
  p.advance(1.0);  // a failed plant is not stepped again
  EXPECT_EQ(p.state()[0], x);
  EXPECT_TRUE(std::isnan(p.theta_true()[0]));  // this FMU declares no theta
}

TEST(PidFmu, CommandsAsTheBuiltInPid) {
  control::FmuLawSettings s;
  s.path = kFmus + "/pid_law.fmu";
  s.inputs[0] = "position_m";
  s.inputs[5] = "reference_m";
  s.parameters = {{"kp", 1000.0}, {"ki", 0.01}, {"kd", 10.0}};
  control::LawContext ctx;
  ctx.dt_s = 1e-3;
  auto law = control::FmuLaw::create(s, ctx);
  ASSERT_TRUE(law) << law.error().message;
  control::Pid pid(control::PidSettings{});
  for (int k = 0; k < 5000; ++k) {
    control::LawInput in;
    in.t_s = k * 1e-3;
    in.reference[0] = 0.05 * std::sin(std::numbers::pi * in.t_s);
    in.m.position_m = 0.049 * std::sin(std::numbers::pi * (in.t_s - 0.01)) + (k % 7) * 1e-6;
    ASSERT_EQ((*law)->step(in), pid.update(in.reference[0] - in.m.position_m, 1e-3)) << k;
  }
  auto bad = s;
  bad.inputs[5] = "reference";
  auto md = *fmi::read_model_description(s.path);
  auto m = control::map_fmu_law(md, bad);
  ASSERT_FALSE(m);
  EXPECT_EQ(
      m.error().message,
      "key 'controller.fmu.inputs.reference': the FMU 'pid_law' has no Real input 'reference' "
      "(its Real inputs: position_m, reference_m)");
}
