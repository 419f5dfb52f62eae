#include "anim/timeline.h"
#include "app/commands.h"
#include "shot/shot.h"
#include "mesh/embree_device.h"
#include "script/resolve.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace hf::app {

namespace {
std::string number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

// Where an object is at a frame: its world transform and what holds it.
struct ObjectPlace {
  std::string name;
  Mat44f transform;                // row vectors: object p -> world p * transform
  std::optional<std::string> holder;  // "RIGHT.INDEX.KNUCKLES2", or none
  Vec3f position, rotateDegrees;   // the transform as OBJECT ... AT ... ROTATE (XYZ, X first) ... SCALE
  float scale = 1;
};

// Every object of the shot at `time` (prepareFrame already run for it). The holder is the joint
// of the OBJECTS interval containing `time` (start <= time <= stop; at a hand-over instant, where
// one interval stops and the next starts, the earlier one's, as grasp::objectToWorldAt has it).
std::vector<ObjectPlace> objectPlaces(const shot::Shot& shot, double time) {
  const script::Program& program = shot.program();
  std::vector<ObjectPlace> places;
  for (std::size_t o = 0; o < program.objects.size(); ++o) {
    ObjectPlace place;
    place.name = program.objects[o].name;
    place.transform = shot.objectTransforms()[o];
    const script::AttachmentDecl* holding = nullptr;
    for (const script::AttachmentDecl& a : program.attachments)
      if (a.objectIndex == static_cast<int>(o) && a.start <= time && time <= a.stop && (!holding || a.start < holding->start)) holding = &a;
    if (holding) place.holder = script::jointName(holding->joint);
    Vec3f scale, shear;
    Imath::extractSHRT(place.transform, scale, shear, place.rotateDegrees, place.position, false);
    // + 0: no "-0" in the listing.
    place.rotateDegrees = Vec3f(degrees(place.rotateDegrees.x) + 0.0f, degrees(place.rotateDegrees.y) + 0.0f, degrees(place.rotateDegrees.z) + 0.0f);
    place.scale = scale.x;
    places.push_back(place);
  }
  return places;
}
}  // namespace

int runPose(const PoseOptions& options) {
  script::SourceManager sources;
  script::Diagnostics diagnostics;
  script::Program program = script::loadScript(options.script, sources, diagnostics, options.limits);
  std::string messages = diagnostics.format(sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  if (diagnostics.hasErrors()) return kExitFailure;
  if (options.format != "table" && options.format != "json") {
    std::fprintf(stderr, "handfactory: error: --format must be table or json, got '%s'\n", options.format.c_str());
    return kExitUsage;
  }

  // --joint takes a joint ("RIGHT.INDEX.KNUCKLES2": all its angles), a parameter
  // ("RIGHT.WRIST.FLEXION") or a group ("CAMERA", "RIGHT.INDEX").
  std::string filter = script::toUpper(options.joint);
  std::vector<const script::Track*> tracks;
  for (const script::Track& track : program.tracks) {
    bool match = filter.empty() || track.name == filter || track.name.rfind(filter + ".", 0) == 0;
    if (match) tracks.push_back(&track);
  }
  if (tracks.empty()) {
    std::vector<std::string> names;
    for (const script::Track& track : program.tracks) {
      names.push_back(track.name);
      std::size_t dot = track.name.rfind('.');
      if (dot != std::string::npos) names.push_back(track.name.substr(0, dot));
    }
    std::vector<std::string_view> views(names.begin(), names.end());
    std::fprintf(stderr, "handfactory: error: --joint: no joint or parameter '%s'%s\n", options.joint.c_str(),
                 script::didYouMean(options.joint, views).c_str());
    return kExitUsage;
  }

  // AUTO_* and REACH keys are solved against the hands and objects, objects are carried by the
  // hands (OBJECTS) and animation clips are converted against the hands' rigs: that needs the
  // whole shot.
  std::unique_ptr<mesh::EmbreeDevice> device;
  std::unique_ptr<shot::Shot> shot;
  if (!program.contacts.empty() || !program.reaches.empty() || !program.objects.empty() || !program.clips.empty()) {
    device = std::make_unique<mesh::EmbreeDevice>();
    script::Diagnostics shotDiagnostics;  // the shot's own: the script's are printed above
    shot = std::make_unique<shot::Shot>(program, *device, shotDiagnostics);
    messages = shotDiagnostics.format(sources);
    if (!messages.empty()) std::fputs(messages.c_str(), stderr);
    if (shotDiagnostics.hasErrors()) return kExitFailure;
    program = shot->program();  // with the solved keys
    tracks.clear();
    for (const script::Track& track : program.tracks)
      if (filter.empty() || track.name == filter || track.name.rfind(filter + ".", 0) == 0) tracks.push_back(&track);
  }
  anim::Timeline timeline(program);
  double time = timeline.frameTime(options.frame);
  std::vector<ObjectPlace> objects;
  if (shot) {
    shot->prepareFrame(options.frame);
    objects = objectPlaces(*shot, time);
  }
  if (options.format == "json") {
    // Insertion order kept: script, frame, time, parameters, objects.
    nlohmann::ordered_json json;
    json["script"] = options.script;
    json["frame"] = options.frame;
    json["time"] = time;
    json["parameters"] = nlohmann::ordered_json::object();
    for (const script::Track* track : tracks) json["parameters"][track->name] = timeline.evaluate(*track, time);
    json["objects"] = nlohmann::ordered_json::array();
    for (const ObjectPlace& place : objects) {
      nlohmann::ordered_json rows = nlohmann::ordered_json::array();
      for (int r = 0; r < 4; ++r) rows.push_back({place.transform[r][0], place.transform[r][1], place.transform[r][2], place.transform[r][3]});
      json["objects"].push_back({{"name", place.name},
                                 {"holder", place.holder ? nlohmann::ordered_json(*place.holder) : nlohmann::ordered_json(nullptr)},
                                 {"transform", rows},
                                 {"position", {place.position.x, place.position.y, place.position.z}},
                                 {"rotate", {place.rotateDegrees.x, place.rotateDegrees.y, place.rotateDegrees.z}},
                                 {"scale", place.scale}});
    }
    // Invalid UTF-8 in a path or a name is replaced rather than thrown: the JSON stays valid.
    const std::string text = json.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
    std::printf("%s\n", text.c_str());
    return kExitOk;
  }
  std::size_t width = 0;
  for (const script::Track* track : tracks) width = std::max(width, track->name.size());
  std::printf("frame %d (%s s)\n", options.frame, number(time).c_str());
  for (const script::Track* track : tracks) {
    const char* keyed = !track->timedKeys.empty() ? "  keyed (clip)" : track->keys.empty() ? "" : "  keyed";
    std::printf("  %-*s  %10s%s\n", static_cast<int>(width), track->name.c_str(), number(timeline.evaluate(*track, time)).c_str(), keyed);
  }
  if (!objects.empty()) std::printf("objects (world: AT x y z, ROTATE x y z degrees, SCALE)\n");
  for (const ObjectPlace& place : objects)
    std::printf("  %-*s  AT %s %s %s  ROTATE %s %s %s  SCALE %s  %s\n", static_cast<int>(width), place.name.c_str(), number(place.position.x).c_str(),
                number(place.position.y).c_str(), number(place.position.z).c_str(), number(place.rotateDegrees.x).c_str(),
                number(place.rotateDegrees.y).c_str(), number(place.rotateDegrees.z).c_str(), number(place.scale).c_str(),
                place.holder ? ("held by " + *place.holder).c_str() : "not held");
  return kExitOk;
}

}  // namespace hf::app
