// The script's commands beyond the first slice: the joint table they name, the paper's commands
// (joints, OBJECTS, AUTO_*) and the actor's scene commands (HAND, ACTOR, JOINT, MATERIAL,
// ENVIRONMENT, OCCLUSION).
#include "temp_dir.h"
#include "script/joints.h"
#include "script/parser.h"
#include "script/resolve.h"

#include "script_test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

using namespace hf::script;
using namespace hf::script::testing;
namespace fs = std::filesystem;

namespace {

std::size_t keyCount(const Program& program, const std::string& track) {
  const Track* t = program.findTrack(track);
  return t ? t->keys.size() : 0;
}

using hf::test::TempDir;

// Loads `text` as dir/shot.hf (so relative file names resolve against dir), expecting no error.
Program loadText(const TempDir& dir, const std::string& text, SourceManager& sources) {
  fs::path script = dir.write("shot.hf", text);
  Diagnostics diagnostics;
  Program program = loadScript(script, sources, diagnostics);
  EXPECT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  return program;
}

// Like expectError, for a script written to dir/shot.hf: exactly one error, at line:col, with `fragment`.
void expectFileError(const TempDir& dir, const std::string& text, int line, int col, const std::string& fragment) {
  fs::path script = dir.write("shot.hf", text);
  SourceManager sources;
  Diagnostics diagnostics;
  loadScript(script, sources, diagnostics);
  ASSERT_EQ(diagnostics.errorCount(), 1) << "script:\n" << text << "\ngot:\n" << diagnostics.format(sources);
  const Diagnostic& error = diagnostics.all().front();
  EXPECT_EQ(error.loc.line, line) << diagnostics.format(sources);
  EXPECT_EQ(error.loc.col, col) << diagnostics.format(sources);
  EXPECT_NE(error.message.find(fragment), std::string::npos) << "wanted '" << fragment << "' in: " << error.message;
}

}  // namespace

TEST(Joints, NamesRoundTripAndDofs) {
  for (int i = 0; i < kJointCount; ++i) {
    JointRef joint = jointAt(i);
    EXPECT_EQ(jointIndex(joint), i);
    std::optional<JointRef> back = jointFromName(jointName(joint));
    ASSERT_TRUE(back.has_value()) << jointName(joint);
    EXPECT_EQ(*back, joint);
  }
  EXPECT_EQ(jointName({Side::Right, JointKind::Knuckle2, Finger::Index}), "RIGHT.INDEX.KNUCKLES2");
  EXPECT_EQ(parameterName({Side::Left, JointKind::Wrist, Finger::Index}, Dof::Pivot), "LEFT.WRIST.PIVOT");
  EXPECT_TRUE(hasDof(JointKind::Shoulder, Dof::Twisting));
  EXPECT_FALSE(hasDof(JointKind::Elbow, Dof::Pivot));
  EXPECT_FALSE(hasDof(JointKind::Wrist, Dof::Twisting));
  EXPECT_FALSE(hasDof(JointKind::Knuckle2, Dof::Pivot));
  EXPECT_EQ(parameterName({Side::Right, JointKind::Knuckle1, Finger::Index}, Dof::Abduction), "RIGHT.INDEX.KNUCKLES1.ABDUCTION");
  // ABDUCTION (ours) exactly where the paper's PIVOT is.
  for (JointKind kind : {JointKind::Shoulder, JointKind::Elbow, JointKind::Wrist, JointKind::Knuckle1, JointKind::Knuckle2, JointKind::Knuckle3})
    EXPECT_EQ(hasDof(kind, Dof::Abduction), hasDof(kind, Dof::Pivot)) << static_cast<int>(kind);
  // ABDUCTION keeps the limits PIVOT had; PIVOT's is a quarter turn everywhere.
  EXPECT_EQ(defaultLimit({Side::Right, JointKind::Shoulder}, Dof::Abduction), 180);
  EXPECT_EQ(defaultLimit({Side::Right, JointKind::Wrist}, Dof::Abduction), 30);
  EXPECT_EQ(defaultLimit({Side::Left, JointKind::Knuckle1, Finger::Index}, Dof::Abduction), 30);
  EXPECT_EQ(defaultLimit({Side::Left, JointKind::Knuckle1, Finger::Thumb}, Dof::Abduction), 45);
  for (JointKind kind : {JointKind::Shoulder, JointKind::Wrist, JointKind::Knuckle1})
    EXPECT_EQ(defaultLimit({Side::Right, kind, Finger::Thumb}, Dof::Pivot), 90);
  EXPECT_FALSE(jointFromName("RIGHT.INDEX.KNUCKLES4").has_value());
}

TEST(Joints, EveryAngleIsATrackAtRestZero) {
  auto parsed = parse("");
  const Program& p = parsed->program;
  ASSERT_EQ(p.joints.size(), static_cast<std::size_t>(kJointCount));
  int tracks = 0;
  for (const JointSettings& joint : p.joints)
    for (int d = 0; d < kDofCount; ++d)
      if (joint.tracks[d] >= 0) {
        ++tracks;
        EXPECT_EQ(p.tracks[joint.tracks[d]].restValue, 0);
        EXPECT_EQ(p.tracks[joint.tracks[d]].name, parameterName(joint.joint, static_cast<Dof>(d)));
      }
  // Per side: shoulder 4 + elbow 2 + wrist 3 + five fingers x (3 + 1 + 1).
  EXPECT_EQ(tracks, 2 * (4 + 2 + 3 + 5 * 5));
}

// A Program not built by the resolver has the same JOINT settings as an empty script (joints.h's
// defaults), only no tracks.
TEST(Joints, ADefaultProgramHasTheScriptsJointDefaults) {
  auto parsed = parse("");
  const Program& resolved = parsed->program;
  const Program plain;
  ASSERT_EQ(plain.joints.size(), resolved.joints.size());
  for (std::size_t i = 0; i < plain.joints.size(); ++i) {
    const JointSettings& a = plain.joints[i];
    const JointSettings& b = resolved.joints[i];
    EXPECT_EQ(a.joint, jointAt(static_cast<int>(i)));
    EXPECT_EQ(a.joint, b.joint);
    EXPECT_EQ(a.name, b.name);
    EXPECT_FALSE(a.axis.has_value());
    for (int d = 0; d < kDofCount; ++d) {
      EXPECT_EQ(a.limits[d], b.limits[d]) << a.name;
      EXPECT_EQ(a.tracks[d], -1) << a.name;
    }
    EXPECT_EQ(a.inflation, b.inflation) << a.name;
    EXPECT_EQ(a.rounding, b.rounding) << a.name;
    EXPECT_EQ(a.muscle, b.muscle) << a.name;
    EXPECT_EQ(a.musclePeak, b.musclePeak) << a.name;
    const bool knuckle = isKnuckle(a.joint.kind);
    EXPECT_EQ(a.inflation, knuckle ? (a.joint.finger == Finger::Thumb ? 0.25 : 0.15) : 0.0) << a.name;
    EXPECT_EQ(a.muscle, knuckle ? 0.15 : 0.0) << a.name;
    EXPECT_EQ(a.rounding, 0.3) << a.name;
    EXPECT_EQ(a.musclePeak, 0.4) << a.name;
  }
}

TEST(PaperCommands, ArmJointsExactlyAsPrinted) {
  auto parsed = parse(
      "SHOULDER RIGHT FLEXION 1 5 1 45\n"
      "SHOULDER LEFT PIVOT 2 2 1 -20\n"
      "SHOULDER RIGHT TWISTING 0 10 5 15\n"
      "ELBOW RIGHT FLEXION 1 3 2 90\n"
      "ELBOW LEFT TWISTING 4 4 1 30\n"
      "WRIST RIGHT FLEXION 1 1 1 10\n"
      "WRIST RIGHT PIVOT 1 2 1 5\n"
      "SHOULDER RIGHT ABDUCTION 3 3 1 -12\n"
      "wrist left abduction 1 1 1 7\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Program& p = parsed->program;
  EXPECT_EQ(keyCount(p, "RIGHT.SHOULDER.FLEXION"), 5u);
  EXPECT_EQ(keyValue(p, "RIGHT.SHOULDER.FLEXION", 3), 45);
  EXPECT_EQ(keyValue(p, "LEFT.SHOULDER.PIVOT", 2), -20);
  EXPECT_EQ(keyCount(p, "RIGHT.SHOULDER.TWISTING"), 3u);  // keys 0, 5, 10
  EXPECT_EQ(keyValue(p, "RIGHT.SHOULDER.TWISTING", 10), 15);
  EXPECT_EQ(keyCount(p, "RIGHT.ELBOW.FLEXION"), 2u);       // keys 1, 3
  EXPECT_EQ(keyValue(p, "LEFT.ELBOW.TWISTING", 4), 30);
  EXPECT_EQ(keyValue(p, "RIGHT.WRIST.PIVOT", 2), 5);
  EXPECT_EQ(keyValue(p, "RIGHT.SHOULDER.ABDUCTION", 3), -12);
  EXPECT_EQ(keyCount(p, "RIGHT.SHOULDER.PIVOT"), 0u);
  EXPECT_EQ(keyValue(p, "LEFT.WRIST.ABDUCTION", 1), 7);
}

TEST(PaperCommands, FingerJointsExactlyAsPrinted) {
  auto parsed = parse(
      "FINGER1 RIGHT THUMB FLEXION 1 2 1 30\n"
      "FINGER1 LEFT PINKY PIVOT 1 2 1 -10\n"
      "FINGER1 RIGHT INDEX ABDUCTION 2 2 1 12\n"
      "FINGER23 RIGHT INDEX KNUCKLES2 1 2 1 60\n"
      "finger23 right middle knuckles3 1 2 1 45\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Program& p = parsed->program;
  EXPECT_EQ(keyValue(p, "RIGHT.THUMB.KNUCKLES1.FLEXION", 2), 30);
  EXPECT_EQ(keyValue(p, "LEFT.PINKY.KNUCKLES1.PIVOT", 1), -10);
  EXPECT_EQ(keyValue(p, "RIGHT.INDEX.KNUCKLES1.ABDUCTION", 2), 12);
  EXPECT_EQ(keyCount(p, "RIGHT.INDEX.KNUCKLES1.PIVOT"), 0u);
  EXPECT_EQ(keyValue(p, "RIGHT.INDEX.KNUCKLES2.FLEXION", 1), 60);
  EXPECT_EQ(keyValue(p, "RIGHT.MIDDLE.KNUCKLES3.FLEXION", 2), 45);
}

TEST(PaperCommands, LaterCommandsOverrideTheSameKey) {
  auto parsed = parse("ELBOW RIGHT FLEXION 1 9 2 40\nELBOW RIGHT FLEXION 5 5 1 100\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors());
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.ELBOW.FLEXION", 3), 40);
  EXPECT_EQ(keyValue(parsed->program, "RIGHT.ELBOW.FLEXION", 5), 100);
  EXPECT_EQ(keyCount(parsed->program, "RIGHT.ELBOW.FLEXION"), 5u);
}

TEST(PaperCommands, JointCommandErrors) {
  expectError("SHOULDER MIDDLE FLEXION 1 2 1 4", 1, 10, "expected side (LEFT or RIGHT)");
  expectError("SHOULDER RIGTH FLEXION 1 2 1 4", 1, 10, "did you mean 'RIGHT'");
  expectError("ELBOW RIGHT PIVOT 1 2 1 4", 1, 13, "expected angle (FLEXION or TWISTING)");
  expectError("ELBOW RIGHT ABDUCTION 1 2 1 4", 1, 13, "expected angle (FLEXION or TWISTING), got 'ABDUCTION'");
  expectError("WRIST RIGHT TWISTING 1 2 1 4", 1, 13, "expected angle (FLEXION, PIVOT or ABDUCTION)");
  expectError("WRIST RIGHT ABDUCTON 1 2 1 4", 1, 13, "did you mean 'ABDUCTION'");
  expectError("SHOULDER LEFT ABDUCTIONS 1 2 1 4", 1, 15, "did you mean 'ABDUCTION'");
  expectError("SHOULDER LEFT PIVOTT 1 2 1 4", 1, 15, "did you mean 'PIVOT'");
  expectError("FINGER1 LEFT RING ABDUCTON 1 2 1 4", 1, 19, "did you mean 'ABDUCTION'");
  expectError("WRIST RIGHT FLEXON 1 2 1 4", 1, 13, "did you mean 'FLEXION'");
  expectError("SHOULDER RIGHT FLEXION 1 2 1", 1, 29, "missing angle (degrees)");
  expectError("SHOULDER RIGHT FLEXION 1 2 1 4 5", 1, 32, "unexpected extra argument '5'");
  expectError("SHOULDER RIGHT FLEXION 2 1 1 4", 1, 26, "key2 (1) is before key1 (2)");
  expectError("SHOULDER RIGHT FLEXION 1 2 0 4", 1, 28, "step");
  expectError("SHOULDER RIGHT FLEXION 1 2 1 ninety", 1, 30, "must be a number");
  expectError("SHOULDER RIGHT FLEXION 1 2 1 nan", 1, 30, "finite");
  expectError("SHOULDER RIGHT FLEXION 1 2 1 400", 1, 30, "must be in [-360, 360]");
  expectError("FINGER1 RIGHT TOE FLEXION 1 2 1 4", 1, 15, "expected finger (THUMB, INDEX, MIDDLE, RING or PINKY)");
  expectError("FINGER1 RIGHT INDX FLEXION 1 2 1 4", 1, 15, "did you mean 'INDEX'");
  expectError("FINGER1 RIGHT INDEX KNUCKLES2 1 2 1 4", 1, 21, "expected angle (FLEXION, PIVOT or ABDUCTION)");
  expectError("\n  ELBOW LEFT ABDUCTION 1 2 1 4", 2, 14, "ELBOW: expected angle");
  expectError("FINGER23 RIGHT INDEX KNUCKLES1 1 2 1 4", 1, 22, "expected knuckle (KNUCKLES2 or KNUCKLES3)");
  expectError("FINGER23 RIGHT INDEX FLEXION 1 2 1 4", 1, 22, "expected knuckle");
  expectError("FINGER23 RIGHT INDEX", 1, 21, "missing knuckle");
}

TEST(PaperCommands, Objects) {
  auto parsed = parse("OBJECT APPLE SPHERE 0.04\nOBJECTS APPLE INDEX RIGHT KNUCKLES2 5 10\nOBJECTS apple THUMB LEFT KNUCKLES3 12 14\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& a = parsed->program.attachments;
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0].objectIndex, 0);
  EXPECT_EQ(a[0].joint, (JointRef{Side::Right, JointKind::Knuckle2, Finger::Index}));
  EXPECT_EQ(a[0].start, 5);
  EXPECT_EQ(a[0].stop, 10);
  EXPECT_EQ(a[1].objectIndex, 0);
  EXPECT_EQ(a[1].joint.side, Side::Left);
  // Our extension: held by KNUCKLES1 or the WRIST (the finger word is then only syntax).
  auto more = parse("OBJECT A SPHERE 1\nOBJECTS A RING RIGHT KNUCKLES1 1 2\nOBJECTS A PINKY LEFT WRIST 3 4\n");
  ASSERT_FALSE(more->diagnostics.hasErrors()) << more->messages();
  EXPECT_EQ(more->program.attachments[0].joint, (JointRef{Side::Right, JointKind::Knuckle1, Finger::Ring}));
  EXPECT_EQ(more->program.attachments[1].joint, (JointRef{Side::Left, JointKind::Wrist, Finger::Index}));
  expectError("OBJECT A SPHERE 1\nOBJECTS A RING RIGHT ELBOW 1 2\n", 2, 22, "ELBOW");
}

TEST(PaperCommands, ObjectsMayBeDeclaredAfterUse) {
  auto parsed = parse("OBJECTS APPLE INDEX RIGHT KNUCKLES2 5 10\nOBJECT apple SPHERE 0.04\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_EQ(parsed->program.attachments[0].objectIndex, 0);
}

TEST(PaperCommands, ObjectsErrors) {
  expectError("OBJECTS PEAR INDEX RIGHT KNUCKLES2 5 10\n", 1, 9, "unknown object 'PEAR' (the script declares no OBJECT)");
  expectError("OBJECT apple SPHERE 1\nOBJECTS APPEL INDEX RIGHT KNUCKLES2 5 10\n", 2, 9, "did you mean 'apple'");
  expectError("OBJECT a SPHERE 1\nOBJECTS a RIGHT INDEX KNUCKLES2 5 10\n", 2, 11, "expected finger");  // paper order: finger then side
  expectError("OBJECT a SPHERE 1\nOBJECTS a INDEX RIGHT KNUCKLES2 10 5\n", 2, 36, "stop time 5 is not after start time 10");
  expectError("OBJECT a SPHERE 1\nOBJECTS a INDEX RIGHT KNUCKLES2 5\n", 2, 34, "missing stop time");
  expectError("OBJECT a SPHERE 1\nOBJECTS a INDEX RIGHT KNUCKLES2 5 10\nOBJECTS a THUMB LEFT KNUCKLES2 8 12\n", 3, 1,
              "a is held by RIGHT.INDEX.KNUCKLES2 from 5 to 10 s (line 2)");
  // Touching intervals hand the object over; they do not overlap.
  EXPECT_FALSE(parse("OBJECT a SPHERE 1\nOBJECTS a INDEX RIGHT KNUCKLES2 5 10\nOBJECTS a THUMB LEFT KNUCKLES2 10 12\n")->diagnostics.hasErrors());
}

TEST(PaperCommands, AutoSolvers) {
  auto parsed = parse(
      "OBJECT APPLE SPHERE 0.04\n"
      "AUTO_WRIST 5 RIGHT 120 APPLE 7\n"
      "AUTO_F_1 5 RIGHT THUMB THUMB_TIP APPLE 12 DIST 0.001 EPS 0.00005\n"
      "AUTO_F_2_3 6 LEFT INDEX KNUCKLES3 88 APPLE 0 HOLD 9\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& c = parsed->program.contacts;
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].command, ContactJoint::Wrist);
  EXPECT_EQ(c[0].key, 5);
  EXPECT_EQ(c[0].joint, (JointRef{Side::Right, JointKind::Wrist, Finger::Index}));
  EXPECT_EQ(*c[0].vertexIndex, 120);
  EXPECT_EQ(c[0].facet, 7);
  EXPECT_EQ(c[0].objectIndex, 0);
  EXPECT_DOUBLE_EQ(c[0].epsilon, 1e-4);
  EXPECT_EQ(c[1].joint, (JointRef{Side::Right, JointKind::Knuckle1, Finger::Thumb}));
  EXPECT_FALSE(c[1].vertexIndex.has_value());
  EXPECT_EQ(c[1].vertex, "THUMB_TIP");
  EXPECT_DOUBLE_EQ(c[1].distance, 0.001);
  EXPECT_DOUBLE_EQ(c[1].epsilon, 0.00005);
  EXPECT_EQ(c[2].joint, (JointRef{Side::Left, JointKind::Knuckle3, Finger::Index}));
  EXPECT_FALSE(c[1].holdUntil.has_value());
  EXPECT_EQ(c[2].holdUntil, 9);
}

TEST(PaperCommands, AutoSolverErrors) {
  const std::string apple = "OBJECT APPLE SPHERE 0.04\n";
  expectError(apple + "AUTO_WRIST RIGHT 5 120 APPLE 7\n", 2, 12, "keyframe must be a number");
  expectError(apple + "AUTO_WRIST 5 RIGHT 120 PEAR 7\n", 2, 24, "unknown object 'PEAR'");
  expectError(apple + "AUTO_WRIST 5 RIGHT -3 APPLE 7\n", 2, 20, "hand vertex must be a vertex number");
  expectError(apple + "AUTO_WRIST 5 RIGHT 12 APPLE -1\n", 2, 29, "object facet must be in");
  expectError(apple + "AUTO_WRIST 5 RIGHT 12 APPLE\n", 2, 28, "missing object facet");
  expectError(apple + "AUTO_F_1 5 RIGHT 12 APPLE 3\n", 2, 18, "expected finger");
  expectError(apple + "AUTO_F_2_3 5 RIGHT INDEX 12 APPLE 3\n", 2, 26, "expected knuckle");
  expectError(apple + "AUTO_F_1 5 RIGHT INDEX 12 APPLE 3 EPS 0\n", 2, 39, "tolerance (metres) must be in");
  expectError(apple + "AUTO_F_1 5 RIGHT INDEX 12 APPLE 3 DISTANCE 0\n", 2, 35, "did you mean 'DIST'");
  expectError(apple + "AUTO_F_1 5 RIGHT INDEX 12 APPLE 3 HOLD 5\n", 2, 40, "HOLD 5 must be a keyframe after 5");
  expectError(apple + "AUTO_F_1 5 RIGHT INDEX 12 APPLE 3 HOLD\n", 2, 39, "missing keyframe to hold to");
  expectError(apple + "AUTO_F_1 5 RIGHT INDEX 12 APPLE 3 HOLD soon\n", 2, 40, "keyframe to hold to must be");
}

TEST(SceneCommands, HandActorDeformRig) {
  auto parsed = parse(
      "HAND RIGHT DEFAULT\nHAND left default\nACTOR POSITION 0 1 2\nACTOR ORIENTATION 90 0 0\nDEFORM LBS\n"
      "RIG MAP RIGHT.INDEX.KNUCKLES2 \"Bone.012\"\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const Program& p = parsed->program;
  ASSERT_TRUE(p.hands[1].has_value());
  EXPECT_TRUE(p.hands[1]->procedural);
  ASSERT_TRUE(p.hands[0].has_value());
  EXPECT_EQ(p.actorPosition, hf::Vec3f(0, 1, 2));
  EXPECT_EQ(p.actorOrientation.x, 90);
  EXPECT_EQ(p.deform, DeformMode::Lbs);
  ASSERT_EQ(p.rigMappings.size(), 1u);
  EXPECT_EQ(p.rigMappings[0].node, "Bone.012");
  EXPECT_EQ(p.rigMappings[0].joint, (JointRef{Side::Right, JointKind::Knuckle2, Finger::Index}));
}

TEST(SceneCommands, HandFromFile) {
  TempDir dir;
  dir.write("hands/mine.glb", "checked by the hand stage");
  fs::path script = dir.write("shot.hf", "HAND RIGHT hands/mine.glb\n");
  SourceManager sources;
  Diagnostics diagnostics;
  Program program = loadScript(script, sources, diagnostics);
  ASSERT_FALSE(diagnostics.hasErrors()) << diagnostics.format(sources);
  EXPECT_FALSE(program.hands[1]->procedural);
  EXPECT_EQ(program.hands[1]->file, dir.path() / "hands/mine.glb");
}

TEST(SceneCommands, SceneCommandErrors) {
  expectError("HAND MIDDLE DEFAULT", 1, 6, "expected side");
  expectError("HAND RIGHT DEFALT", 1, 12, "did you mean 'DEFAULT'");
  expectError("HAND RIGHT gone.glb", 1, 12, "cannot find file");
  expectError("HAND RIGHT DEFAULT\nHAND RIGHT DEFAULT", 2, 6, "already declared (line 1)");
  expectError("ACTOR PLACE 0 0 0", 1, 7, "expected POSITION or ORIENTATION");
  expectError("ACTOR POSITION 0 0", 1, 19, "missing position z");
  expectError("DEFORM SKIN", 1, 8, "expected deformation (JLD, LBS, DQS or RIGID)");
  expectError("RIG SET RIGHT.WRIST \"x\"", 1, 5, "expected MAP");
  expectError("RIG MAP RIGHT.INDEX.KNUCKLE2 \"x\"", 1, 9, "did you mean 'RIGHT.INDEX.KNUCKLES2'");
  expectError("RIG MAP RIGHT.WRIST", 1, 20, "missing node name");
}

TEST(SceneCommands, Joint) {
  auto parsed = parse(
      "JOINT RIGHT INDEX KNUCKLES2 AXIS 0 0 2 MAXANGLE 100 INFLATION 0.5 ROUNDING 0.25 MUSCLE 0.3 MUSCLEPEAK 0.6\n"
      "JOINT LEFT WRIST MAXANGLE 70\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const JointSettings& j = parsed->program.joint({Side::Right, JointKind::Knuckle2, Finger::Index});
  ASSERT_TRUE(j.axis.has_value());
  EXPECT_EQ(*j.axis, hf::Vec3f(0, 0, 1));
  EXPECT_EQ(j.limits[static_cast<int>(Dof::Flexion)], 100);
  EXPECT_EQ(j.inflation, 0.5);
  EXPECT_EQ(j.rounding, 0.25);
  EXPECT_EQ(j.muscle, 0.3);
  EXPECT_EQ(j.musclePeak, 0.6);
  EXPECT_EQ(parsed->program.joint({Side::Left, JointKind::Wrist, Finger::Index}).limits[0], 70);
  // Defaults: rounding and muscle on for fingers, off for the arm.
  const JointSettings& elbow = parsed->program.joint({Side::Right, JointKind::Elbow, Finger::Index});
  EXPECT_EQ(elbow.inflation, 0);
  EXPECT_EQ(parsed->program.joint({Side::Right, JointKind::Knuckle3, Finger::Ring}).limits[0], 90);
}

TEST(SceneCommands, JointErrors) {
  expectError("JOINT RIGHT INDEX MAXANGLE 90", 1, 19, "expected knuckle (KNUCKLES1, KNUCKLES2 or KNUCKLES3)");
  expectError("JOINT RIGHT KNEE MAXANGLE 90", 1, 13, "expected joint");
  expectError("JOINT RIGHT INDEX KNUCKLES2", 1, 28, "missing a setting");
  expectError("JOINT RIGHT INDEX KNUCKLES2 AXIS 0 0 0", 1, 29, "AXIS must not be zero");
  expectError("JOINT RIGHT INDEX KNUCKLES2 MAXANGLE 0", 1, 38, "must be in [1, 180]");
  expectError("JOINT RIGHT INDEX KNUCKLES2 MUSCLEPEAK 1", 1, 40, "must be in");
  expectError("JOINT RIGHT INDEX KNUCKLES2 INFLATE 1", 1, 29, "did you mean 'INFLATION'");
}

TEST(SceneCommands, Material) {
  auto parsed = parse("OBJECT cup BOX 1 1 1\nMATERIAL cup BASECOLOR 0.9 0.9 1 ROUGHNESS 0.1 METALLIC 1\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const MaterialDecl& m = parsed->program.materials.at(0);
  EXPECT_EQ(m.object, "cup");
  EXPECT_FLOAT_EQ(*m.roughness, 0.1f);
  EXPECT_FLOAT_EQ(*m.metallic, 1.0f);
  expectError("MATERIAL mug ROUGHNESS 1", 1, 10, "unknown object 'mug'");
  expectError("OBJECT cup BOX 1 1 1\nMATERIAL cup", 2, 13, "missing a setting");
  expectError("OBJECT cup BOX 1 1 1\nMATERIAL cup ROUGHNESS 2", 2, 24, "must be in [0, 1]");
}

TEST(SceneCommands, MaterialSkinAndNails) {
  // SKIN and NAILS (any case) are both hands' skin and nails: no OBJECT is needed.
  auto parsed = parse(
      "MATERIAL SKIN BASECOLOR 0.8 0.6 0.5 ROUGHNESS 0.5 WRAP 0.4 SUBSURFACE 1 0.5 0.4\n"
      "material nails roughness 0.2 METALLIC 0 NORMALSCALE 0.5 ALPHACUTOFF 0.3\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  const auto& materials = parsed->program.materials;
  ASSERT_EQ(materials.size(), 2u);
  const MaterialDecl& skin = materials[0];
  EXPECT_EQ(skin.target, MaterialTarget::Skin);
  ASSERT_TRUE(skin.baseColor && skin.roughness && skin.wrap && skin.subsurfaceColor);
  EXPECT_EQ(*skin.baseColor, hf::Color3f(0.8f, 0.6f, 0.5f));
  EXPECT_FLOAT_EQ(*skin.roughness, 0.5f);
  EXPECT_FLOAT_EQ(*skin.wrap, 0.4f);
  EXPECT_EQ(*skin.subsurfaceColor, hf::Color3f(1.0f, 0.5f, 0.4f));
  EXPECT_FALSE(skin.metallic || skin.texture || skin.normalMap || skin.normalScale || skin.alphaCutoff);
  EXPECT_EQ(skin.loc.line, 1);
  const MaterialDecl& nails = materials[1];
  EXPECT_EQ(nails.target, MaterialTarget::Nails);
  ASSERT_TRUE(nails.roughness && nails.metallic && nails.normalScale && nails.alphaCutoff);
  EXPECT_FLOAT_EQ(*nails.roughness, 0.2f);
  EXPECT_FLOAT_EQ(*nails.metallic, 0.0f);
  EXPECT_FLOAT_EQ(*nails.normalScale, 0.5f);
  EXPECT_FLOAT_EQ(*nails.alphaCutoff, 0.3f);
  EXPECT_FALSE(nails.wrap.has_value());
  // An object target stays an object target.
  auto cup = parse("OBJECT cup BOX 1 1 1\nMATERIAL cup WRAP 0\n");
  ASSERT_FALSE(cup->diagnostics.hasErrors()) << cup->messages();
  EXPECT_EQ(cup->program.materials.at(0).target, MaterialTarget::Object);
  EXPECT_EQ(cup->program.materials.at(0).object, "cup");
}

TEST(SceneCommands, MaterialTexturesResolveAgainstTheScriptFolder) {
  TempDir dir;
  dir.write("tex/albedo.png", "read by the renderer");
  dir.write("tex/normal.png", "read by the renderer");
  SourceManager sources;
  Program program = loadText(dir,
                             "OBJECT cup BOX 1 1 1\n"
                             "MATERIAL cup TEXTURE tex/albedo.png NORMALMAP tex/normal.png NORMALSCALE 2\n"
                             "MATERIAL SKIN TEXTURE \"tex/albedo.png\"\n",
                             sources);
  ASSERT_EQ(program.materials.size(), 2u);
  const MaterialDecl& cup = program.materials[0];
  ASSERT_TRUE(cup.texture && cup.normalMap && cup.normalScale);
  EXPECT_EQ(*cup.texture, dir.path() / "tex/albedo.png");
  EXPECT_EQ(*cup.normalMap, dir.path() / "tex/normal.png");
  EXPECT_EQ(cup.textureLoc.line, 2);
  EXPECT_EQ(cup.textureLoc.col, 22);
  EXPECT_EQ(cup.normalMapLoc.col, 47);
  EXPECT_FLOAT_EQ(*cup.normalScale, 2.0f);
  const MaterialDecl& skin = program.materials[1];
  EXPECT_EQ(skin.target, MaterialTarget::Skin);
  ASSERT_TRUE(skin.texture.has_value());
  EXPECT_EQ(*skin.texture, dir.path() / "tex/albedo.png");
  EXPECT_EQ(skin.textureLoc.line, 3);
  EXPECT_EQ(skin.textureLoc.col, 23);
  EXPECT_FALSE(skin.normalMap.has_value());
}

TEST(SceneCommands, MaterialErrors) {
  const std::string allSettings = "(BASECOLOR, METALLIC, ROUGHNESS, WRAP, SUBSURFACE, TEXTURE, NORMALMAP, NORMALSCALE or ALPHACUTOFF)";
  expectError("MATERIAL SKIN WRAP 2", 1, 20, "MATERIAL: wrap must be in [0, 1], got 2");
  expectError("MATERIAL NAILS WRAP -0.1", 1, 21, "wrap must be in [0, 1]");
  expectError("MATERIAL SKIN", 1, 14, "MATERIAL: missing a setting " + allSettings);
  expectError("MATERIAL SKIN SHINE 1", 1, 15, "MATERIAL: expected material setting " + allSettings + ", got 'SHINE'");
  expectError("MATERIAL SKIN ROUGHNES 0.5", 1, 15, "got 'ROUGHNES'; did you mean 'ROUGHNESS'?");
  expectError("MATERIAL SKIN NORMALSCAL 1", 1, 15, "did you mean 'NORMALSCALE'");
  expectError("MATERIAL SKIN SUBSURFACE 1 0.5", 1, 31, "missing subsurface colour blue");
  expectError("MATERIAL SKIN SUBSURFACE 1 -0.5 0", 1, 28, "subsurface colour green must be in");
  expectError("MATERIAL SKIN NORMALSCALE 11", 1, 27, "normal scale must be in [0, 10], got 11");
  expectError("MATERIAL SKIN NORMALSCALE -1", 1, 27, "normal scale must be in [0, 10]");
  expectError("MATERIAL NAILS ALPHACUTOFF 1.5", 1, 28, "alpha cutoff must be in [0, 1], got 1.5");
  expectError("MATERIAL SKIN TEXTURE", 1, 22, "MATERIAL: missing texture file");
  expectError("MATERIAL SKIN TEXTURE missing.png", 1, 23, "MATERIAL: cannot find file '");
  expectError("MATERIAL NAILS NORMALMAP gone.png", 1, 26, "MATERIAL: cannot find file '");
  expectError("MATERIAL NAILS NORMALMAP \"\"", 1, 26, "cannot find file");
  // An object target must be declared somewhere in the script; SKIN and NAILS are suggested too.
  expectError("OBJECT cup BOX 1 1 1\nMATERIAL cpu ROUGHNESS 1", 2, 10, "unknown object 'cpu'; did you mean 'cup'?");
  expectError("MATERIAL SKINN ROUGHNESS 1", 1, 10, "unknown object 'SKINN'; did you mean 'SKIN'?");
  expectError("MATERIAL nothing ROUGHNESS 1", 1, 10, "unknown object 'nothing' (the script declares no OBJECT)");
  // The object is checked after the settings: a bad setting is the one error.
  expectError("MATERIAL mug WRAP 3", 1, 19, "wrap must be in");
}

TEST(SceneCommands, MaterialTextureMissingInTheScriptFolder) {
  TempDir dir;
  dir.write("tex/albedo.png", "x");
  // Resolved against the script's folder, and the message names the resolved path.
  expectFileError(dir, "OBJECT cup BOX 1 1 1\nMATERIAL cup TEXTURE tex/albdo.png\n", 2, 22,
                  "MATERIAL: cannot find file '" + (dir.path() / "tex/albdo.png").string() + "'");
  expectFileError(dir, "MATERIAL SKIN TEXTURE tex/albedo.png NORMALMAP tex\n", 1, 48, "cannot find file");  // a directory
}

TEST(SceneCommands, Environment) {
  TempDir dir;
  dir.write("env/studio.exr", "read by the renderer");
  dir.write("env/sunset.exr", "read by the renderer");
  {
    SourceManager sources;
    Program p = loadText(dir, "ENVIRONMENT env/studio.exr INTENSITY 2.5 ROTATE 400\n", sources);
    ASSERT_TRUE(p.environment.has_value());
    EXPECT_EQ(p.environment->file, dir.path() / "env/studio.exr");
    EXPECT_EQ(p.environment->fileLoc.line, 1);
    EXPECT_EQ(p.environment->fileLoc.col, 13);
    EXPECT_EQ(p.environment->loc.col, 1);
    EXPECT_FLOAT_EQ(p.environment->intensity, 2.5f);
    EXPECT_FLOAT_EQ(p.environment->rotate, 40.0f);  // kept within a turn
    EXPECT_EQ(p.ambient, hf::Color3f(0.06f, 0.065f, 0.075f));  // the constant stays as it was
  }
  {
    // Defaults, and the last ENVIRONMENT wins.
    SourceManager sources;
    Program p = loadText(dir, "environment env/studio.exr INTENSITY 3\nENVIRONMENT \"env/sunset.exr\" rotate -90\n", sources);
    ASSERT_TRUE(p.environment.has_value());
    EXPECT_EQ(p.environment->file, dir.path() / "env/sunset.exr");
    EXPECT_EQ(p.environment->loc.line, 2);
    EXPECT_FLOAT_EQ(p.environment->intensity, 1.0f);
    EXPECT_FLOAT_EQ(p.environment->rotate, -90.0f);
  }
  {
    // ENVIRONMENT r g b is the constant colour (AMBIENT) and drops a map written before it.
    SourceManager sources;
    Program p = loadText(dir, "ENVIRONMENT env/studio.exr\nENVIRONMENT 0.2 0.3 +0.4\n", sources);
    EXPECT_FALSE(p.environment.has_value());
    EXPECT_EQ(p.ambient, hf::Color3f(0.2f, 0.3f, 0.4f));
  }
  {
    // AMBIENT sets the constant only: a map stays in use.
    SourceManager sources;
    Program p = loadText(dir, "ENVIRONMENT env/studio.exr\nAMBIENT 0 0 0\n", sources);
    EXPECT_TRUE(p.environment.has_value());
    EXPECT_EQ(p.ambient, hf::Color3f(0, 0, 0));
  }
  EXPECT_FALSE(parse("")->program.environment.has_value());
}

TEST(SceneCommands, EnvironmentErrors) {
  expectError("ENVIRONMENT missing.exr", 1, 13, "ENVIRONMENT: cannot find file '");
  expectError("ENVIRONMENT", 1, 12, "ENVIRONMENT: missing an image file or a colour r g b");
  expectError("ENVIRONMENT 0.1 0.2 blue", 1, 21, "ENVIRONMENT: environment blue must be a number, got 'blue'");
  expectError("ENVIRONMENT 0.1 0.2", 1, 20, "missing environment blue");
  expectError("ENVIRONMENT -1 0 0", 1, 13, "environment red must be in");
  expectError("ENVIRONMENT nan 0 0", 1, 13, "finite");
  expectError("ENVIRONMENT 1 1 1 INTENSITY 2", 1, 19, "unexpected extra argument 'INTENSITY'");
  expectError("ENVIRONMENT intensity 2", 1, 13, "ENVIRONMENT: missing the image file before INTENSITY");
  TempDir dir;
  dir.write("sky.exr", "x");
  expectFileError(dir, "ENVIRONMENT sky.exr ROTATION 90\n", 1, 21,
                  "ENVIRONMENT: expected environment option (INTENSITY or ROTATE), got 'ROTATION'; did you mean 'ROTATE'?");
  expectFileError(dir, "ENVIRONMENT sky.exr BRIGHT 2\n", 1, 21, "expected environment option (INTENSITY or ROTATE), got 'BRIGHT'");
  expectFileError(dir, "ENVIRONMENT sky.exr INTENSITY -1\n", 1, 31, "intensity must be in [0, ");
  expectFileError(dir, "ENVIRONMENT sky.exr INTENSITY 2e6\n", 1, 31, "intensity must be in [0, ");
  expectFileError(dir, "ENVIRONMENT sky.exr ROTATE\n", 1, 27, "missing rotation (degrees)");
  expectFileError(dir, "ENVIRONMENT sky.exr ROTATE inf\n", 1, 28, "finite");
  expectFileError(dir, "ENVIRONMENT skies.exr\n", 1, 13, "cannot find file '" + (dir.path() / "skies.exr").string() + "'");
}

TEST(SceneCommands, Occlusion) {
  auto defaults = parse("");
  EXPECT_FLOAT_EQ(defaults->program.occlusionRadius, 0.1f);
  EXPECT_EQ(defaults->program.occlusionSamples, 1);
  auto parsed = parse("OCCLUSION 0.25 SAMPLES 8\n");
  ASSERT_FALSE(parsed->diagnostics.hasErrors()) << parsed->messages();
  EXPECT_FLOAT_EQ(parsed->program.occlusionRadius, 0.25f);
  EXPECT_EQ(parsed->program.occlusionSamples, 8);
  // Each OCCLUSION sets both: without SAMPLES it is one ray again. 0 turns occlusion off.
  auto off = parse("OCCLUSION 0.2 samples 64\nocclusion 0\n");
  ASSERT_FALSE(off->diagnostics.hasErrors()) << off->messages();
  EXPECT_FLOAT_EQ(off->program.occlusionRadius, 0.0f);
  EXPECT_EQ(off->program.occlusionSamples, 1);
  EXPECT_FLOAT_EQ(parse("OCCLUSION 100")->program.occlusionRadius, 100.0f);
}

TEST(SceneCommands, OcclusionErrors) {
  expectError("OCCLUSION -0.1", 1, 11, "OCCLUSION: radius (metres) must be in [0, 100], got -0.1");
  expectError("OCCLUSION 101", 1, 11, "must be in [0, 100]");
  expectError("OCCLUSION", 1, 10, "OCCLUSION: missing radius (metres)");
  expectError("OCCLUSION far", 1, 11, "must be a number, got 'far'");
  expectError("OCCLUSION 0.1 SAMPLES 0", 1, 23, "OCCLUSION: samples (rays per pixel sample) must be in [1, 64], got 0");
  expectError("OCCLUSION 0.1 SAMPLES 65", 1, 23, "must be in [1, 64]");
  expectError("OCCLUSION 0.1 SAMPLES 2.5", 1, 23, "whole number");
  expectError("OCCLUSION 0.1 SAMPLES", 1, 22, "missing samples (rays per pixel sample)");
  expectError("OCCLUSION 0.1 SAMPELS 4", 1, 15, "expected occlusion option (SAMPLES), got 'SAMPELS'; did you mean 'SAMPLES'?");
}
