// handfactory check --contacts: where a grasp penetrates its object, and how near each fingertip is.
#include "app/commands.h"
#include "app/shot.h"
#include "grasp/intersection.h"
#include "jld/segments.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace hf::app {

namespace {

// The frames to look at: each keyframe's (rounded to the nearest frame, in the shot's range), or
// every frame of the range.
std::vector<std::pair<int, int>> framesToCheck(const Shot& shot, bool everyFrame) {
  const anim::Timeline& timeline = shot.timeline();
  const auto [first, last] = timeline.frameRange();
  std::vector<std::pair<int, int>> frames;  // (frame, key or -1)
  if (everyFrame) {
    for (int f = first; f <= last; ++f) frames.push_back({f, -1});
    return frames;
  }
  std::set<int> keys;
  for (const script::Track& track : shot.program().tracks)
    for (const script::ScalarKey& k : track.keys) keys.insert(k.key);
  for (const script::KeyTiming& k : shot.program().keyTimings) keys.insert(k.key);
  std::set<int> seen;
  for (int key : keys) {
    const int frame = static_cast<int>(std::lround(timeline.keyTime(key) * timeline.fps()));
    if (frame >= first && frame <= last && seen.insert(frame).second) frames.push_back({frame, key});
  }
  if (frames.empty()) frames.push_back({first, -1});
  return frames;
}

}  // namespace

int reportContacts(Shot& shot, const CheckOptions& options) {
  const script::Program& program = shot.program();
  const double fps = shot.timeline().fps();
  std::printf("contacts in %s (%s)\n", options.script.c_str(), options.everyFrame ? "every frame" : "at each keyframe");
  for (const grasp::ContactResult& c : shot.contacts()) {
    const script::ContactSolve& solve = program.contacts[c.contact];
    std::printf("  %s:%d: solved %s at key %d: %.3f degrees, vertex %u at %.3f mm from facet %d of %s (%.3f mm from the facet itself, nearest "
                "facet %ld), %d halvings\n",
                std::string(solve.loc.file).c_str(), solve.loc.line, script::jointName(solve.joint).c_str(), solve.key, c.angle, c.vertex, c.distance * 1000.0,
                solve.facet, solve.object.c_str(), c.trueDistance * 1000.0, c.nearestFacet, c.steps);
  }
  float deepest = 0;
  int deepestFrame = 0;
  std::string deepestObject;
  for (const auto& [frame, key] : framesToCheck(shot, options.everyFrame)) {
    shot.prepareFrame(frame);
    if (key >= 0) std::printf("frame %d (key %d, %.6g s)\n", frame, key, frame / fps);
    else std::printf("frame %d (%.6g s)\n", frame, frame / fps);
    std::vector<grasp::Solid> solids;
    for (std::size_t o = 0; o < program.objects.size(); ++o) solids.push_back(grasp::makeSolid(shot.objectModels()[o], shot.objectTransforms()[o]));
    for (const Shot::HandView& hand : shot.hands()) {
      const char* side = script::kSideNames[static_cast<int>(hand.side)].data();
      for (std::size_t o = 0; o < solids.size(); ++o) {
        if (solids[o].indices.empty()) continue;
        const std::vector<grasp::Penetration> inside = grasp::penetrations(solids[o], hand.positions);
        if (inside.empty()) continue;
        const auto worst = std::max_element(inside.begin(), inside.end(), [](const auto& a, const auto& b) { return a.depth < b.depth; });
        std::printf("  %s hand in %s: %zu vertices inside, deepest %.3f mm (vertex %u)\n", side, program.objects[o].name.c_str(), inside.size(),
                    worst->depth * 1000.0, worst->vertex);
        // Per bone (each vertex's nearest segment at rest), its deepest vertex and the facet nearest
        // to it: what to move, or which vertex and facet to give an AUTO_* command instead.
        const jld::SegmentSet segments = jld::handSegments(shot.skeleton(), hand.side);
        std::vector<const grasp::Penetration*> deepestOfBone(segments.segments.size(), nullptr);
        for (const grasp::Penetration& p : inside) {
          const int segment = jld::nearestSegment(shot.skeleton(), segments, hand.model->skin.positions[p.vertex]);
          if (segment < 0) continue;
          const grasp::Penetration*& d = deepestOfBone[static_cast<std::size_t>(segment)];
          if (!d || p.depth > d->depth) d = &p;
        }
        for (std::size_t g = 0; g < segments.segments.size(); ++g) {
          if (!deepestOfBone[g]) continue;
          const jld::Segment& seg = segments.segments[g];
          const long facet = grasp::nearestFacet(solids[o], hand.positions[deepestOfBone[g]->vertex]);
          std::printf("    bone %s to %s: %.3f mm (vertex %u, nearest facet %ld)\n", shot.skeleton().joints[static_cast<std::size_t>(seg.proximal)].name.c_str(),
                      shot.skeleton().joints[static_cast<std::size_t>(seg.distal)].name.c_str(), deepestOfBone[g]->depth * 1000.0,
                      deepestOfBone[g]->vertex, facet);
        }
        if (options.vertices)
          for (const grasp::Penetration& p : inside) std::printf("      vertex %u: %.3f mm\n", p.vertex, p.depth * 1000.0);
        if (worst->depth > deepest) {
          deepest = worst->depth;
          deepestFrame = frame;
          deepestObject = program.objects[o].name;
        }
      }
      // Each fingertip's distance to the nearest object (negative: inside it).
      std::string line = std::string("  ") + side + " fingertips:";
      bool any = false;
      for (int f = 0; f < 5; ++f) {
        const Vec3f tip = hand.positions[hand.tips[f]];
        float best = std::numeric_limits<float>::infinity();
        std::size_t nearest = 0;
        long facet = -1;
        for (std::size_t o = 0; o < solids.size(); ++o) {
          if (solids[o].indices.empty()) continue;
          float d = 0;
          const long near = grasp::nearestFacet(solids[o], tip, &d);
          if (grasp::windingNumber(solids[o], tip) > 0.5) d = -d;
          if (std::abs(d) < std::abs(best)) {
            best = d;
            nearest = o;
            facet = near;
          }
        }
        if (!std::isfinite(best)) continue;
        char text[128];
        std::snprintf(text, sizeof text, "%s %s %.3f mm (%s facet %ld, vertex %u)", any ? "," : "", script::kFingerNames[static_cast<std::size_t>(f)].data(),
                      best * 1000.0, program.objects[nearest].name.c_str(), facet, hand.tips[f]);
        line += text;
        any = true;
      }
      if (any) std::printf("%s\n", line.c_str());
    }
  }
  if (deepest > 0) std::printf("deepest: %.3f mm inside %s at frame %d\n", deepest * 1000.0, deepestObject.c_str(), deepestFrame);
  else std::printf("deepest: no hand vertex inside an object\n");
  if (options.maxDepth >= 0 && deepest * 1000.0 > options.maxDepth) {
    std::fprintf(stderr, "%s: a hand vertex is %.3f mm inside %s at frame %d, deeper than --max-depth %.3f mm\n", options.script.c_str(),
                 deepest * 1000.0, deepestObject.c_str(), deepestFrame, options.maxDepth);
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace hf::app
