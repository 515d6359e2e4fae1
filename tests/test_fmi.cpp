// FMI 2.0, the importer: the model description parser, the archive and the loader's refusals
// (each bad FMU refused with a message naming what is wrong) and the mapping's checks. The
// rig's own FMUs through it: tests/test_rig_fmus.cpp.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "fmi/fmu.hpp"
#include "fmu_test_files.hpp"
#include "plant_fmu/fmu_plant.hpp"

using namespace hil;
using namespace hil::testing;
namespace fs = std::filesystem;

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
