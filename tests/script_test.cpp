// The script stage: tokens with locations, diagnostics, and every command of the first slice.
#include "script/diagnostics.h"
#include "script/lexer.h"
#include "script/parser.h"
#include "script/resolve.h"

#include "script_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace hf::script;
using namespace hf::script::testing;


TEST(Lexer, WordsCarryLineAndColumn) {
  SourceManager sources;
  Diagnostics diagnostics;
  const SourceFile& file = sources.addText("a.hf", "# comment\n  FPS  25 # trailing\n\n\tkey 1 2\n");
  std::vector<TokenLine> lines = tokenize(file, diagnostics);
  ASSERT_EQ(lines.size(), 2u);
  ASSERT_EQ(lines[0].tokens.size(), 2u);
  EXPECT_EQ(lines[0].tokens[0].text, "FPS");
  EXPECT_EQ(lines[0].tokens[0].loc.line, 2);
  EXPECT_EQ(lines[0].tokens[0].loc.col, 3);
  EXPECT_EQ(lines[0].tokens[1].text, "25");
  EXPECT_EQ(lines[0].tokens[1].loc.col, 8);
  EXPECT_EQ(lines[0].endLoc.col, 10);
  EXPECT_EQ(lines[1].tokens[0].loc.line, 4);
  EXPECT_EQ(lines[1].tokens[0].loc.col, 2);
  EXPECT_EQ(lines[0].tokens[0].loc.file, "a.hf");
  EXPECT_FALSE(diagnostics.hasErrors());
}

TEST(Lexer, QuotedWordsKeepSpacesAndHashes) {
  SourceManager sources;
  Diagnostics diagnostics;
  const SourceFile& file = sources.addText("a.hf", "OBJECT x \"my file #2.glb\" \"say \\\"hi\\\"\"\r\n");
  std::vector<TokenLine> lines = tokenize(file, diagnostics);
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].tokens.size(), 4u);
  EXPECT_EQ(lines[0].tokens[2].text, "my file #2.glb");
  EXPECT_TRUE(lines[0].tokens[2].quoted);
  EXPECT_EQ(lines[0].tokens[2].length, 16);
  EXPECT_EQ(lines[0].tokens[3].text, "say \"hi\"");
  EXPECT_FALSE(diagnostics.hasErrors());
}

TEST(Lexer, UnterminatedQuoteIsAnError) {
  SourceManager sources;
  Diagnostics diagnostics;
  const SourceFile& file = sources.addText("a.hf", "OUTPUT \"frames/x.####\n");
  tokenize(file, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1);
  EXPECT_EQ(diagnostics.all()[0].loc.col, 8);
  EXPECT_NE(diagnostics.all()[0].message.find("unterminated"), std::string::npos);
}

TEST(Diagnostics, PrintsFileLineColumnSourceAndCaret) {
  auto parsed = parse("FPS 24\nCAMRA EYE 0 1 4\n");
  EXPECT_EQ(parsed->messages(),
            "test.hf:2:1: error: unknown command 'CAMRA'; did you mean 'CAMERA'?\n"
            "    CAMRA EYE 0 1 4\n"
            "    ^~~~~\n");
}

TEST(Diagnostics, ReportsEveryErrorNotJustTheFirst) {
  auto parsed = parse("FPS fast\nRESOLUTION 0 10\nBOGUS\nSAMPLES 4 4\n");
  EXPECT_EQ(parsed->diagnostics.errorCount(), 4) << parsed->messages();
  std::vector<int> lines;
  for (const Diagnostic& d : parsed->diagnostics.all()) lines.push_back(d.loc.line);
  EXPECT_EQ(lines, (std::vector<int>{1, 2, 3, 4}));
}

TEST(Diagnostics, DidYouMeanOnlyForCloseWords) {
  std::vector<std::string_view> words = {"CAMERA", "LIGHT", "OBJECT"};
  EXPECT_EQ(closestMatch("camra", words), "CAMERA");
  EXPECT_EQ(closestMatch("LIHGT", words), "LIGHT");
  EXPECT_EQ(closestMatch("Q", words), "");
  EXPECT_EQ(closestMatch("SHOULDER", words), "");
}

TEST(Diagnostics, CaretKeepsTabs) {
  auto parsed = parse("\tFPS x\n");
  EXPECT_NE(parsed->messages().find("    \tFPS x\n    \t    ^\n"), std::string::npos) << parsed->messages();
}

TEST(Commands, KeywordsAreCaseInsensitive) {
  auto parsed = parse("fps 30\nResolution 64 48\nsamples 2\n");
  EXPECT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(parsed->program.fps, 30);
  EXPECT_EQ(parsed->program.width, 64);
  EXPECT_EQ(parsed->program.height, 48);
  EXPECT_EQ(parsed->program.samples, 2);
}

TEST(Commands, Defaults) {
  auto parsed = parse("");
  const Program& p = parsed->program;
  EXPECT_EQ(p.fps, 24);
  EXPECT_EQ(p.width, 1920);
  EXPECT_EQ(p.height, 1080);
  EXPECT_FALSE(p.output.has_value());
  EXPECT_FALSE(p.firstFrame.has_value());
  ASSERT_NE(p.findTrack("CAMERA.FOV"), nullptr);
  EXPECT_EQ(p.findTrack("CAMERA.FOV")->restValue, 40);
}

TEST(Commands, Fps) {
  EXPECT_EQ(parse("FPS 25")->program.fps, 25);
  EXPECT_EQ(parse("FPS 23.976")->program.fps, 23.976);
  expectError("FPS", 1, 4, "missing frames per second");
  expectError("FPS 0", 1, 5, "must be in");
  expectError("FPS -24", 1, 5, "must be in");
  expectError("FPS twenty", 1, 5, "must be a number");
  expectError("FPS 24 25", 1, 8, "unexpected extra argument '25'");
  expectError("FPS nan", 1, 5, "finite");
  expectError("FPS inf", 1, 5, "finite");
  expectError("FPS 1e999", 1, 5, "finite");
  expectError("FPS 24fps", 1, 5, "must be a number");
  expectError("FPS \"24\"", 1, 5, "must be a number");
}

TEST(Commands, Key) {
  auto parsed = parse("KEY 2 1.5\nKEY 1 0.5 TENSION 0.5 BIAS -0.25 CONTINUITY 1\nKEY 2 1.75\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& keys = parsed->program.keyTimings;
  ASSERT_EQ(keys.size(), 2u);
  EXPECT_EQ(keys[0].key, 1);  // sorted by key
  EXPECT_EQ(keys[0].time, 0.5);
  EXPECT_EQ(keys[0].tension, 0.5);
  EXPECT_EQ(keys[0].bias, -0.25);
  EXPECT_EQ(keys[0].continuity, 1);
  EXPECT_EQ(keys[1].time, 1.75);  // the later KEY 2 overrides
  expectError("KEY 1", 1, 6, "missing time");
  expectError("KEY 1.5 2", 1, 5, "whole number");
  expectError("KEY -1 2", 1, 5, "must be in");
  expectError("KEY 1 2 TENSION 2", 1, 17, "must be in [-1, 1]");
  expectError("KEY 1 2 TENSHUN 0", 1, 9, "did you mean 'TENSION'");
  expectError("KEY 1 2 BIAS", 1, 13, "missing bias");
}

TEST(Commands, KeyTimesMustIncreaseWithKeyNumbers) {
  // Key 3 keeps its default time of 3 s, which is before key 2's explicit 10 s.
  auto parsed = parse("KEY 2 10\nCAMERA FOV 2 3 1 30\n");
  ASSERT_EQ(parsed->diagnostics.errorCount(), 1) << parsed->messages();
  EXPECT_NE(parsed->diagnostics.all()[0].message.find("key 3 (3 s by default) is not after key 2 (10 s)"), std::string::npos)
      << parsed->messages();
  EXPECT_FALSE(parse("KEY 2 10\nKEY 3 12\nCAMERA FOV 2 3 1 30\n")->diagnostics.hasErrors());
}

TEST(Commands, Frames) {
  auto parsed = parse("FRAMES 10 20");
  ASSERT_TRUE(parsed->program.firstFrame && parsed->program.lastFrame);
  EXPECT_EQ(*parsed->program.firstFrame, 10);
  EXPECT_EQ(*parsed->program.lastFrame, 20);
  expectError("FRAMES 20 10", 1, 11, "before first frame");
  expectError("FRAMES 1", 1, 9, "missing last frame");
  expectError("FRAMES 1 2.5", 1, 10, "whole number");
}

TEST(Commands, ResolutionSamplesOutputBackground) {
  auto parsed = parse("RESOLUTION 320 240\nSAMPLES 9\nOUTPUT \"out dir/shot.####.exr\"\nBACKGROUND 0.1 0.2 0.3\nAMBIENT 0 0 0\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Program& p = parsed->program;
  EXPECT_EQ(p.width, 320);
  EXPECT_EQ(p.samples, 9);
  ASSERT_TRUE(p.output);
  EXPECT_EQ(p.output->pattern, "out dir/shot.####.exr");
  EXPECT_FLOAT_EQ(p.background.z, 0.3f);
  EXPECT_FLOAT_EQ(p.ambient.x, 0.0f);
  expectError("RESOLUTION -320 240", 1, 12, "must be in [1, 16384]");
  expectError("RESOLUTION 320", 1, 15, "missing height");
  expectError("RESOLUTION 320 nan", 1, 16, "finite");
  expectError("RESOLUTION 99999 10", 1, 12, "must be in");
  expectError("SAMPLES 0", 1, 9, "must be in");
  expectError("OUTPUT", 1, 7, "missing file pattern");
  expectError("OUTPUT a b", 1, 10, "unexpected extra argument");
  expectError("BACKGROUND 1 1", 1, 15, "missing background blue");
  expectError("BACKGROUND -1 0 0", 1, 12, "must be in");
}

TEST(Commands, CameraConstantAndKeyed) {
  auto parsed = parse("CAMERA EYE 1 2 3\nCAMERA LOOKAT 0 10 2 4 5 6\nCAMERA FOV 35\nCAMERA UP 0 0 1 0 1 0\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Program& p = parsed->program;
  EXPECT_EQ(p.findTrack("CAMERA.EYE.Y")->restValue, 2);
  EXPECT_TRUE(p.findTrack("CAMERA.EYE.Y")->keys.empty());
  // LOOKAT at keys 0, 2, ..., 10
  const Track* lookX = p.findTrack("CAMERA.LOOKAT.X");
  ASSERT_EQ(lookX->keys.size(), 6u);
  EXPECT_EQ(lookX->keys[1].key, 2);
  EXPECT_EQ(lookX->keys[5].key, 10);
  EXPECT_EQ(keyValue(p, "CAMERA.LOOKAT.Z", 4), 6);
  EXPECT_EQ(p.findTrack("CAMERA.FOV")->restValue, 35);
  EXPECT_EQ(keyValue(p, "CAMERA.UP.Y", 0), 1);
}

TEST(Commands, CameraLaterKeysOverrideEarlierOnes) {
  auto parsed = parse("CAMERA FOV 1 5 1 30\nCAMERA FOV 3 3 1 50\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors());
  EXPECT_EQ(keyValue(parsed->program, "CAMERA.FOV", 2), 30);
  EXPECT_EQ(keyValue(parsed->program, "CAMERA.FOV", 3), 50);
  EXPECT_EQ(parsed->program.findTrack("CAMERA.FOV")->keys.size(), 5u);
}

TEST(Commands, CameraErrors) {
  expectError("CAMERA", 1, 7, "missing camera parameter");
  expectError("CAMERA EYES 0 0 0", 1, 8, "did you mean 'EYE'");
  expectError("CAMERA EYE 0 0", 1, 12, "expected x y z or <key1> <key2> <step> x y z, got 2 arguments");
  expectError("CAMERA FOV 0", 1, 12, "must be in");
  expectError("CAMERA FOV 180", 1, 12, "must be in");
  expectError("CAMERA FOV 5 1 1 30", 1, 14, "key2 (1) is before key1 (5)");
  expectError("CAMERA FOV 1 5 0 30", 1, 16, "step");
  expectError("CAMERA EYE 0 0 x", 1, 16, "must be a number");
  expectError("CAMERA FOV 0 2000000 1 30", 1, 14, "must be in");
  expectError("CAMERA FOV 0 900000 1 30", 1, 21, "more than 100000 keys");
}

TEST(Commands, Lights) {
  auto parsed = parse("LIGHT key POINT 1 2 3 INTENSITY 50 COLOR 1 0.9 0.8\nLIGHT sun SUN 0 -2 0\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& lights = parsed->program.lights;
  ASSERT_EQ(lights.size(), 2u);
  EXPECT_EQ(lights[0].kind, LightKind::Point);
  EXPECT_EQ(lights[0].position, hf::Vec3f(1, 2, 3));
  EXPECT_EQ(lights[0].intensity, 50);
  EXPECT_FLOAT_EQ(lights[0].color.z, 0.8f);
  EXPECT_EQ(lights[1].kind, LightKind::Sun);
  EXPECT_FLOAT_EQ(lights[1].direction.y, -1.0f);  // normalised
  expectError("LIGHT", 1, 6, "missing light name");
  expectError("LIGHT a LAMP 0 0 0", 1, 9, "expected light type (POINT, SUN, SPOT or AREA)");
  expectError("LIGHT a POINT 0 0", 1, 18, "missing position z");
  expectError("LIGHT a SUN 0 0 0", 1, 13, "must not be zero");
  expectError("LIGHT a SUN 0 -1 0 INTENSITY -1", 1, 30, "must be in");
  expectError("LIGHT a SUN 0 -1 0 BRIGHT 2", 1, 20, "expected light option");
  expectError("LIGHT a SUN 0 -1 0\nLIGHT A POINT 0 1 0", 2, 7, "already exists (line 1)");
  auto area = parse("LIGHT box AREA 0 2 0  1 0 0  0 0 1 INTENSITY 5");
  ASSERT_FALSE(area->diagnostics.hasErrors()) << area->messages();
  EXPECT_EQ(area->program.lights[0].kind, LightKind::Area);
  EXPECT_EQ(area->program.lights[0].edgeV, hf::Vec3f(0, 0, 1));
  expectError("LIGHT a AREA 0 0 0 1 0 0 2 0 0", 1, 14, "must span a rectangle");
  expectError("LIGHT a AREA 0 0 0 1 0 0 0 0", 1, 29, "missing edge v z");
}

TEST(Commands, SpotLights) {
  auto parsed = parse(
      "LIGHT key SPOT 0 2 1 0 -3 0 ANGLE 25 SOFTNESS 4 INTENSITY 40 COLOR 1 1 0.9\n"
      "LIGHT plain spot 1 1 1 1 0 0\n"
      "LIGHT narrow SPOT 0 1 0 0 0 -1 ANGLE 3\n"
      "LIGHT wide SPOT 0 1 0 0 0 -1 SOFTNESS 90 ANGLE 90\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& lights = parsed->program.lights;
  ASSERT_EQ(lights.size(), 4u);
  EXPECT_EQ(lights[0].kind, LightKind::Spot);
  EXPECT_EQ(lights[0].position, hf::Vec3f(0, 2, 1));
  EXPECT_EQ(lights[0].direction, hf::Vec3f(0, -1, 0));  // normalised
  EXPECT_FLOAT_EQ(lights[0].coneAngle, 25);
  EXPECT_FLOAT_EQ(lights[0].coneSoftness, 4);
  EXPECT_FLOAT_EQ(lights[0].intensity, 40);
  EXPECT_FLOAT_EQ(lights[0].color.z, 0.9f);
  // Defaults: a 30 degree cone fading over its outer 5 degrees, intensity 30 like POINT.
  EXPECT_EQ(lights[1].kind, LightKind::Spot);
  EXPECT_EQ(lights[1].direction, hf::Vec3f(1, 0, 0));
  EXPECT_FLOAT_EQ(lights[1].coneAngle, 30);
  EXPECT_FLOAT_EQ(lights[1].coneSoftness, 5);
  EXPECT_FLOAT_EQ(lights[1].intensity, 30);
  // A cone narrower than the default softness fades over its whole angle.
  EXPECT_FLOAT_EQ(lights[2].coneAngle, 3);
  EXPECT_FLOAT_EQ(lights[2].coneSoftness, 3);
  // SOFTNESS is checked against the ANGLE written after it, and may equal it.
  EXPECT_FLOAT_EQ(lights[3].coneAngle, 90);
  EXPECT_FLOAT_EQ(lights[3].coneSoftness, 90);
}

TEST(Commands, SpotLightErrors) {
  expectError("LIGHT a SPOT 0 2 0 0 0 0", 1, 20, "LIGHT: SPOT direction must not be zero");
  expectError("LIGHT a SPOT 0 2 0", 1, 19, "missing direction x");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 ANGLE 0", 1, 33, "cone angle (degrees) must be in [0.01, 90], got 0");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 ANGLE 91", 1, 33, "cone angle (degrees) must be in [0.01, 90], got 91");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 ANGLE", 1, 32, "missing cone angle");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 SOFTNESS -1", 1, 36, "cone softness (degrees) must be in [0, 90]");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 ANGLE 10 SOFTNESS 20", 1, 45, "LIGHT: SOFTNESS 20 is more than the cone's ANGLE of 10 degrees");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 SOFTNESS 20 ANGLE 10", 1, 36, "SOFTNESS 20 is more than the cone's ANGLE of 10 degrees");
  expectError("LIGHT a SPOT 0 2 0 0 -1 0 ANGEL 20", 1, 27, "expected light option (INTENSITY, COLOR, ANGLE or SOFTNESS), got 'ANGEL'; did you mean 'ANGLE'?");
  expectError("LIGHT a SPOTT 0 2 0 0 -1 0", 1, 9, "did you mean 'SPOT'");
  // ANGLE and SOFTNESS belong to spot lights only.
  expectError("LIGHT a POINT 0 1 0 ANGLE 20", 1, 21, "LIGHT: ANGLE is for SPOT lights, not POINT");
  expectError("LIGHT a SUN 0 -1 0 SOFTNESS 2", 1, 20, "LIGHT: SOFTNESS is for SPOT lights, not SUN");
  expectError("LIGHT a area 0 2 0 1 0 0 0 0 1 angle 20", 1, 32, "ANGLE is for SPOT lights, not AREA");
  expectError("LIGHT a POINT 0 1 0 BRIGHT 2", 1, 21, "expected light option (INTENSITY or COLOR), got 'BRIGHT'");
}

TEST(Commands, ObjectsBuiltIn) {
  auto parsed = parse("OBJECT ball SPHERE 0.25 AT 1 2 3 ROTATE 0 90 0 SCALE 2 COLOR 1 0 0\nOBJECT crate box 1 2 3\nOBJECT floor PLANE\nOBJECT floor2 PLANE 4 AT 0 -1 0\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& objects = parsed->program.objects;
  ASSERT_EQ(objects.size(), 4u);
  EXPECT_EQ(objects[0].shape, ObjectShape::Sphere);
  EXPECT_FLOAT_EQ(objects[0].radius, 0.25f);
  EXPECT_EQ(objects[0].at, hf::Vec3f(1, 2, 3));
  EXPECT_EQ(objects[0].rotate, hf::Vec3f(0, 90, 0));
  EXPECT_FLOAT_EQ(objects[0].scale, 2);
  ASSERT_TRUE(objects[0].color);
  EXPECT_EQ(objects[1].shape, ObjectShape::Box);
  EXPECT_EQ(objects[1].size, hf::Vec3f(1, 2, 3));
  EXPECT_EQ(objects[2].shape, ObjectShape::Plane);
  EXPECT_FLOAT_EQ(objects[2].size.x, 20.0f);
  EXPECT_FLOAT_EQ(objects[3].size.x, 4.0f);
  EXPECT_EQ(objects[3].at, hf::Vec3f(0, -1, 0));
}

TEST(Commands, ObjectErrors) {
  expectError("OBJECT", 1, 7, "missing object name");
  expectError("OBJECT a", 1, 9, "missing object file or shape");
  expectError("OBJECT a SPHER 1", 1, 10, "did you mean 'SPHERE'");
  expectError("OBJECT a SPHERE", 1, 16, "missing sphere radius");
  expectError("OBJECT a SPHERE -1", 1, 17, "must be in");
  expectError("OBJECT a BOX 1 1", 1, 17, "missing box size z");
  expectError("OBJECT a SPHERE 1 AT 0 0", 1, 25, "missing position z");
  expectError("OBJECT a SPHERE 1 SCALE 0", 1, 25, "must be in");
  expectError("OBJECT a SPHERE 1 SIZE 2", 1, 19, "expected object option");
  expectError("OBJECT a missing.glb", 1, 10, "cannot find file");
  expectError("OBJECT a SPHERE 1\nOBJECT A BOX 1 1 1", 2, 8, "already exists (line 1)");
  // SKIN and NAILS are MATERIAL's words for the hands.
  expectError("OBJECT SKIN SPHERE 1", 1, 8, "OBJECT: 'SKIN' cannot name an object: SKIN is reserved for the hands' skin (MATERIAL SKIN)");
  expectError("OBJECT nails BOX 1 1 1", 1, 8, "OBJECT: 'nails' cannot name an object: NAILS is reserved for the hands' nails (MATERIAL NAILS)");
  expectError("OBJECT \"Skin\" missing.glb", 1, 8, "SKIN is reserved");
  EXPECT_FALSE(parse("OBJECT skins SPHERE 1\nOBJECT nail SPHERE 1\n")->diagnostics.hasErrors());
}

TEST(Commands, ObjectFilesResolveAgainstTheScriptFolder) {
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "hf_script_test_objects";
  std::filesystem::create_directories(dir / "assets");
  std::ofstream(dir / "assets" / "thing.glb") << "not really glTF; the mesh stage checks content";
  std::ofstream(dir / "shot.hf") << "OBJECT thing assets/thing.glb\n";
  SourceManager sources;
  Diagnostics diagnostics;
  Program program = loadScript(dir / "shot.hf", sources, diagnostics);
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  ASSERT_EQ(program.objects.size(), 1u);
  EXPECT_EQ(program.objects[0].file, dir / "assets" / "thing.glb");
  EXPECT_EQ(program.objects[0].fileLoc.col, 14);
  std::filesystem::remove_all(dir);
}

TEST(Commands, UnknownCommands) {
  expectError("LIHGT a SUN 0 -1 0", 1, 1, "did you mean 'LIGHT'");
  expectError("ENVIROMENT sky.exr", 1, 1, "unknown command 'ENVIROMENT'; did you mean 'ENVIRONMENT'?");
  expectError("OCCLUSON 0.1", 1, 1, "did you mean 'OCCLUSION'");
  expectError("   WOBBLE", 1, 4, "unknown command 'WOBBLE'");
  auto parsed = parse("WOBBLE");
  EXPECT_EQ(parsed->diagnostics.all()[0].message.find("did you mean"), std::string::npos);
}

TEST(LoadScript, MissingFileIsLocatedAtThePath) {
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript("/nonexistent/shot.hf", sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1);
  EXPECT_EQ(diagnostics.format(sources), "/nonexistent/shot.hf: error: cannot read script: no such file\n");
}

TEST(LoadScript, DirectoryIsNotAScript) {
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(std::filesystem::temp_directory_path(), sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1);
  EXPECT_NE(diagnostics.format(sources).find("is a directory"), std::string::npos);
}

TEST(LoadScript, BinaryGarbageGivesDiagnosticsNotACrash) {
  std::string garbage;
  for (int i = 0; i < 4096; ++i) garbage += static_cast<char>((i * 7919) % 256);
  auto parsed = parse(garbage);
  EXPECT_TRUE(parsed->diagnostics.hasErrors());
  EXPECT_FALSE(parsed->messages().empty());
}

TEST(Lexer, HashInsideAWordIsNotAComment) {
  auto parsed = parse("OUTPUT frames/shot.####.exr # the frames\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(parsed->program.output->pattern, "frames/shot.####.exr");
}

TEST(Commands, HandDefaultDetail) {
  // Without DETAIL the default hand has the default level of detail (3 mm cells); DETAIL mm sets it,
  // per side, case-insensitively.
  auto parsed = parse("HAND RIGHT DEFAULT DETAIL 2\nhand left default\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& right = parsed->program.hands[static_cast<std::size_t>(Side::Right)];
  const auto& left = parsed->program.hands[static_cast<std::size_t>(Side::Left)];
  ASSERT_TRUE(right && left);
  EXPECT_TRUE(right->procedural);
  EXPECT_FLOAT_EQ(right->detailMillimetres, 2.0f);
  EXPECT_FLOAT_EQ(left->detailMillimetres, 3.0f);
  parsed = parse("HAND LEFT DEFAULT detail 0.5\nHAND RIGHT DEFAULT DETAIL 20\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_FLOAT_EQ(parsed->program.hands[static_cast<std::size_t>(Side::Left)]->detailMillimetres, 0.5f);
  EXPECT_FLOAT_EQ(parsed->program.hands[static_cast<std::size_t>(Side::Right)]->detailMillimetres, 20.0f);

  expectError("HAND RIGHT DEFAULT DETAIL 0.1", 1, 27, "must be in [0.5, 20]");
  expectError("HAND LEFT DEFAULT DETAIL 50", 1, 26, "must be in [0.5, 20]");
  expectError("HAND RIGHT DEFAULT DETAIL", 1, 26, "missing detail");
  expectError("HAND RIGHT DEFAULT DETAIL fine", 1, 27, "must be a number, got 'fine'");
  expectError("HAND RIGHT DEFAULT DETAIL 2 3", 1, 29, "unexpected extra argument '3'");
  expectError("HAND RIGHT DEFAULT DETAL 2", 1, 20, "did you mean 'DETAIL'");
  // DETAIL is only for the procedural DEFAULT hand.
  expectError("HAND RIGHT x.glb DETAIL 2", 1, 18, "DETAIL");
}
