// check --contacts' grasps: each held object's contacts with the holding hand and their
// force-closure quality (grasp_report.h).
#include "app/grasp_report.h"

#include "grasp/intersection.h"
#include "grasp/penetration.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

namespace hf::app {

namespace {

// A hold's time, in frames of the shot, within a hundredth of a frame (the frame times are
// frame / fps, not exact in binary).
constexpr double kFrameTimeTolerance = 0.01;

std::optional<shot::Shot::HandView> handOf(const shot::Shot& shot, script::Side side) {
  for (const shot::Shot::HandView& hand : shot.hands())
    if (hand.side == side) return hand;
  return std::nullopt;
}

std::string holdTitle(const script::AttachmentDecl& hold) {
  char text[256];
  std::snprintf(text, sizeof text, "%s held by %s from %.6g s to %.6g s", hold.object.c_str(), script::jointName(hold.joint).c_str(), hold.start,
                hold.stop);
  return text;
}

void printContact(const grasp::HandContact& c) {
  const grasp::HandPart part = grasp::handPart(c.part);
  std::printf("    %-6s %-10s point %.5f %.5f %.5f, normal %+.4f %+.4f %+.4f, gap %+.3f mm (vertex %u, facet %u)\n", part.digitName().data(),
              part.phalanxName().data(), c.point.x, c.point.y, c.point.z, c.normal.x, c.normal.y, c.normal.z, c.gap * 1000.0, c.vertex, c.facet);
}

nlohmann::json vec(const Vec3f& v) { return nlohmann::json::array({v.x, v.y, v.z}); }
nlohmann::json vec(const Vec3d& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

nlohmann::json holdJson(const shot::Shot& shot, const GraspReport& report, std::size_t h) {
  const script::AttachmentDecl& hold = shot.program().attachments[h];
  return {{"object", hold.object},
          {"side", script::kSideNames[static_cast<int>(hold.joint.side)]},
          {"joint", script::jointName(hold.joint)},
          {"start", hold.start},
          {"stop", hold.stop},
          {"start_frame", report.startFrame(h)}};
}

nlohmann::json graspJson(const shot::Shot& shot, const GraspReport& report, const GraspMeasure& g) {
  nlohmann::json contacts = nlohmann::json::array();
  for (const grasp::HandContact& c : g.contacts) {
    const grasp::HandPart part = grasp::handPart(c.part);
    contacts.push_back({{"digit", part.digitName()},
                        {"phalanx", part.phalanxName()},
                        {"point", vec(c.point)},
                        {"surface_point", vec(c.surfacePoint)},
                        {"normal", vec(c.normal)},
                        {"gap_mm", c.gap * 1000.0},
                        {"vertex", c.vertex},
                        {"facet", c.facet}});
  }
  nlohmann::json j = holdJson(shot, report, g.hold);
  j["hand_posed"] = g.handPosed;
  j["contacts"] = contacts;
  j["digits_without_contact"] = g.digitsWithoutContact;
  j["quality"] = {{"force_closure", g.quality.forceClosure},
                  {"epsilon", g.quality.epsilon},
                  {"wrenches", g.quality.wrenches},
                  {"facets", g.quality.facets},
                  {"weakest_direction", g.quality.weakestDirection},
                  {"reason", g.quality.reason},
                  {"centre", vec(g.reference.centre)},
                  {"length_scale_m", g.reference.lengthScale}};
  return j;
}

}  // namespace

GraspReport::GraspReport(const shot::Shot& shot) : shot_(shot) {
  for (const shot::Shot::HandView& hand : shot.hands())
    parts_[static_cast<int>(hand.side)] = grasp::handParts(shot.skeleton(), hand.side, hand.model->skin.positions);
}

int GraspReport::startFrame(std::size_t hold) const {
  const anim::Timeline& timeline = shot_.timeline();
  const auto [first, last] = timeline.frameRange();
  const int frame = static_cast<int>(std::lround(shot_.program().attachments[hold].start * timeline.fps()));
  return std::clamp(frame, first, last);
}

std::vector<std::size_t> GraspReport::activeAt(int frame) const {
  const double fps = shot_.timeline().fps();
  std::vector<std::size_t> active;
  const std::vector<script::AttachmentDecl>& holds = shot_.program().attachments;
  for (std::size_t h = 0; h < holds.size(); ++h)
    if (frame >= holds[h].start * fps - kFrameTimeTolerance && frame <= holds[h].stop * fps + kFrameTimeTolerance) active.push_back(h);
  return active;
}

GraspMeasure GraspReport::measure(std::size_t h) const {
  GraspMeasure g;
  g.hold = h;
  const script::AttachmentDecl& hold = shot_.program().attachments[h];
  // The resolver links every hold to its object; an object whose asset failed to load is empty.
  grasp::Solid solid;
  if (hold.objectIndex >= 0 && static_cast<std::size_t>(hold.objectIndex) < shot_.objectModels().size()) {
    const std::size_t o = static_cast<std::size_t>(hold.objectIndex);
    solid = grasp::makeSolid(shot_.objectModels()[o], shot_.objectTransforms()[o]);
  }
  g.reference = grasp::objectReference(solid.positions, solid.indices);
  const std::optional<shot::Shot::HandView> hand = handOf(shot_, hold.joint.side);
  g.handPosed = hand && hand->posed;
  if (g.handPosed && !solid.indices.empty()) {
    const grasp::SurfaceIndex object(shot_.device(), solid.positions, solid.indices);
    g.contacts = grasp::handContacts(object, hand->positions, parts_[static_cast<int>(hold.joint.side)], hand->model->skin.indices);
  }
  g.digitsWithoutContact = grasp::digitsWithoutContact(g.contacts);
  const std::vector<grasp::GraspContact> contacts = grasp::graspContacts(g.contacts);
  g.quality = grasp::graspQuality(contacts, g.reference);
  const std::string side(script::kSideNames[static_cast<int>(hold.joint.side)]);
  if (!hand) g.quality.reason = "the script has no " + side + " hand: no contacts";
  else if (!hand->posed) g.quality.reason = "the " + side + " hand is not posed (its error above): no contacts";
  else if (solid.indices.empty()) g.quality.reason = "the object has no surface (its error above): no contacts";
  return g;
}

int printGrasps(shot::Shot& shot) {
  const GraspReport report(shot);
  std::printf("grasps: each held object's contacts (one per phalanx and the palm, within %.1f mm or inside; gap negative inside) and "
              "force-closure quality (epsilon metric, friction %.1f, %d cone edges, torque over the object's largest radius)\n",
              grasp::kContactDistance * 1000.0, grasp::kDefaultFriction, grasp::kDefaultConeEdges);
  if (report.empty()) {
    std::printf("  no held object (no OBJECTS interval)\n");
    return 0;
  }
  int notClosure = 0;
  const double fps = shot.timeline().fps();
  for (std::size_t h = 0; h < shot.program().attachments.size(); ++h) {
    const int frame = report.startFrame(h);
    shot.prepareFrame(frame);
    const GraspMeasure g = report.measure(h);
    const script::AttachmentDecl& hold = shot.program().attachments[h];
    std::printf("  %s, at frame %d (%.6g s): %zu contact%s\n", holdTitle(hold).c_str(), frame, frame / fps, g.contacts.size(),
                g.contacts.size() == 1 ? "" : "s");
    for (const grasp::HandContact& c : g.contacts) printContact(c);
    if (g.quality.forceClosure)
      std::printf("    quality: force closure, epsilon %.6f (%d wrenches, %d hull facets; centre %.5f %.5f %.5f, length scale %.3f mm; "
                  "weakest along force %+.2f %+.2f %+.2f, torque %+.2f %+.2f %+.2f)\n",
                  g.quality.epsilon, g.quality.wrenches, g.quality.facets, g.reference.centre.x, g.reference.centre.y, g.reference.centre.z,
                  g.reference.lengthScale * 1000.0, g.quality.weakestDirection[0], g.quality.weakestDirection[1], g.quality.weakestDirection[2],
                  g.quality.weakestDirection[3], g.quality.weakestDirection[4], g.quality.weakestDirection[5]);
    else {
      ++notClosure;
      std::printf("    quality: not force closure, epsilon %.6f (%d wrenches)\n", g.quality.epsilon, g.quality.wrenches);
      std::printf("  warning: %s at frame %d is not force closure: %s%s%s\n", hold.object.c_str(), frame, g.quality.reason.c_str(),
                  g.digitsWithoutContact.empty() ? "" : "; digits without contact: ", g.digitsWithoutContact.c_str());
    }
  }
  return notClosure;
}

int reportContactsJson(shot::Shot& shot, const CheckOptions& options) {
  const GraspReport report(shot);
  const double fps = shot.timeline().fps();
  nlohmann::json holds = nlohmann::json::array();
  for (std::size_t h = 0; h < shot.program().attachments.size(); ++h) {
    shot.prepareFrame(report.startFrame(h));
    holds.push_back(graspJson(shot, report, report.measure(h)));  // at its start frame
  }
  nlohmann::json frames = nlohmann::json::array();
  for (const auto& [frame, key] : checkFrames(shot, options.everyFrame)) {
    shot.prepareFrame(frame);
    nlohmann::json grasps = nlohmann::json::array();
    for (std::size_t h : report.activeAt(frame)) grasps.push_back(graspJson(shot, report, report.measure(h)));
    frames.push_back({{"frame", frame}, {"key", key >= 0 ? nlohmann::json(key) : nlohmann::json()}, {"time", frame / fps}, {"grasps", grasps}});
  }
  const nlohmann::json document = {{"script", options.script},
                                   {"friction", grasp::kDefaultFriction},
                                   {"cone_edges", grasp::kDefaultConeEdges},
                                   {"contact_distance_mm", std::round(grasp::kContactDistance * 1e9) / 1e6},  // 0.5, not the float's 0.50000002
                                   {"holds", holds},
                                   {"frames", frames}};
  std::printf("%s\n", document.dump(2).c_str());
  return kExitOk;
}

}  // namespace hf::app
