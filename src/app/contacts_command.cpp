// handfactory check --contacts: what the AUTO_* solved, where a grasp penetrates its object, and each
// fingertip's and bone's nearest facet of every object nearby.
#include "app/commands.h"
#include "app/shot.h"
#include "grasp/facet_tree.h"
#include "grasp/intersection.h"
#include "jld/segments.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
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

// What each AUTO_* solved (or that it did not: its error is printed above), one line each.
void printSolves(const Shot& shot) {
  const script::Program& program = shot.program();
  std::vector<const grasp::ContactResult*> solved(program.contacts.size(), nullptr);
  for (const grasp::ContactResult& c : shot.contacts()) solved[c.contact] = &c;
  for (std::size_t i = 0; i < program.contacts.size(); ++i) {
    const script::ContactSolve& solve = program.contacts[i];
    const std::string where = std::string(solve.loc.file) + ":" + std::to_string(solve.loc.line);
    const grasp::ContactResult* c = solved[i];
    if (!c) {
      std::printf("  %s: not solved %s at key %d (the error above)\n", where.c_str(), script::jointName(solve.joint).c_str(), solve.key);
      continue;
    }
    std::printf("  %s: solved %s at key %d: %.3f degrees, vertex %u at %.3f mm from facet %d of %s (%.3f mm from the facet itself, nearest "
                "facet %ld at %.3f mm), %d halvings%s\n",
                where.c_str(), script::jointName(solve.joint).c_str(), solve.key, c->angle, c->vertex, c->distance * 1000.0, solve.facet,
                solve.object.c_str(), c->trueDistance * 1000.0, c->nearestFacet, c->nearestFacetDistance * 1000.0, c->steps,
                c->offFacet ? ", OFF THE FACET" : "");
  }
}

// How far check --contacts looks for each fingertip's and bone's nearest facets (metres).
constexpr float kNearbyDistance = 0.1f;

// Each bone's vertices: the hand's segments (jld::handSegments), each vertex on its nearest segment
// at rest, as the penetration report assigns them.
struct HandBones {
  jld::SegmentSet segments;
  std::vector<std::vector<std::uint32_t>> vertices;  // per segment
};
HandBones handBones(const Shot& shot, const Shot::HandView& hand) {
  HandBones bones;
  bones.segments = jld::handSegments(shot.skeleton(), hand.side);
  bones.vertices.resize(bones.segments.segments.size());
  const std::vector<Vec3f>& rest = hand.model->skin.positions;
  for (std::uint32_t v = 0; v < rest.size(); ++v) {
    const int segment = jld::nearestSegment(shot.skeleton(), bones.segments, rest[v]);
    if (segment >= 0) bones.vertices[static_cast<std::size_t>(segment)].push_back(v);
  }
  return bones;
}

// The objects where prepareFrame put them, each with its facet tree.
struct PlacedObjects {
  std::vector<grasp::Solid> solids;  // per Program::objects entry (empty: not loaded)
  std::vector<std::unique_ptr<grasp::FacetTree>> trees;
};
PlacedObjects placeObjects(const Shot& shot) {
  PlacedObjects placed;
  const std::size_t count = shot.objectModels().size();
  placed.solids.reserve(count);  // the trees keep references into it
  for (std::size_t o = 0; o < count; ++o) placed.solids.push_back(grasp::makeSolid(shot.objectModels()[o], shot.objectTransforms()[o]));
  for (const grasp::Solid& solid : placed.solids) placed.trees.push_back(std::make_unique<grasp::FacetTree>(solid));
  return placed;
}

// Per fingertip (one line each) and per bone (a line for each bone near anything), the nearest facet
// of every object within kNearbyDistance: its distance (negative: the vertex is inside the object),
// and for a bone the vertex of it nearest to that object. A bone's vertex nearest to the surface
// may be just inside it; a bone's deepest vertex is in the penetration lines.
void printNearestFacets(const Shot& shot, const Shot::HandView& hand, const HandBones& bones, const PlacedObjects& objects) {
  const script::Program& program = shot.program();
  const char* side = script::kSideNames[static_cast<int>(hand.side)].data();
  if (!hand.posed) {
    std::printf("  %s fingertips and bones: the hand is not posed (its error above)\n", side);
    return;
  }
  struct Near {
    std::size_t object;
    long facet;
    float distance;  // signed
    std::uint32_t vertex;
  };
  // Of `vertices`, for every object, the one nearest to it within kNearbyDistance.
  auto nearest = [&](std::span<const std::uint32_t> vertices) {
    std::vector<Near> found;
    for (std::size_t o = 0; o < objects.solids.size(); ++o) {
      if (objects.solids[o].indices.empty()) continue;
      float best = kNearbyDistance;
      Near near{o, -1, 0, 0};
      for (std::uint32_t v : vertices) {
        float d = 0;
        // Within the best so far: the tree prunes all but the few boxes that could beat it.
        const long facet = objects.trees[o]->nearest(hand.positions[v], best, &d);
        if (facet >= 0 && (near.facet < 0 || d < best)) {
          best = d;
          near = {o, facet, d, v};
        }
      }
      if (near.facet < 0) continue;
      if (grasp::windingNumber(objects.solids[o], hand.positions[near.vertex]) > 0.5) near.distance = -near.distance;
      found.push_back(near);
    }
    return found;
  };
  auto describe = [&](const std::vector<Near>& found, bool withVertex) {
    std::string text;
    for (const Near& n : found) {
      char item[160];
      if (withVertex)
        std::snprintf(item, sizeof item, "%s %.3f mm (facet %ld, vertex %u)", program.objects[n.object].name.c_str(), n.distance * 1000.0, n.facet, n.vertex);
      else
        std::snprintf(item, sizeof item, "%s %.3f mm (facet %ld)", program.objects[n.object].name.c_str(), n.distance * 1000.0, n.facet);
      text += (text.empty() ? "" : ", ") + std::string(item);
    }
    return text;
  };
  std::printf("  %s fingertips and bones: the nearest facet of each object within %.0f mm (negative: inside)\n", side, kNearbyDistance * 1000.0);
  for (int f = 0; f < 5; ++f) {
    const std::uint32_t tip[1] = {hand.tips[f]};
    const std::vector<Near> found = nearest(tip);
    std::printf("    %s tip (vertex %u): %s\n", script::kFingerNames[static_cast<std::size_t>(f)].data(), tip[0],
                found.empty() ? "no object within 100 mm" : describe(found, false).c_str());
  }
  for (std::size_t g = 0; g < bones.segments.segments.size(); ++g) {
    const std::vector<Near> found = nearest(bones.vertices[g]);
    if (found.empty()) continue;
    const jld::Segment& seg = bones.segments.segments[g];
    std::printf("    bone %s to %s: %s\n", shot.skeleton().joints[static_cast<std::size_t>(seg.proximal)].name.c_str(),
                shot.skeleton().joints[static_cast<std::size_t>(seg.distal)].name.c_str(), describe(found, true).c_str());
  }
}

}  // namespace

int strictContactStatus(const Shot& shot, const CheckOptions& options) {
  int off = 0;
  for (const grasp::ContactResult& c : shot.contacts()) off += c.offFacet ? 1 : 0;
  if (off == 0) return kExitOk;
  std::fprintf(stderr, "%s: %d AUTO_* solve%s off %s facet (--strict)\n", options.script.c_str(), off, off == 1 ? " ends" : "s end",
               off == 1 ? "its" : "their");
  return kExitFailure;
}

int reportContacts(Shot& shot, const CheckOptions& options) {
  const script::Program& program = shot.program();
  const double fps = shot.timeline().fps();
  std::printf("contacts in %s (%s)\n", options.script.c_str(), options.everyFrame ? "every frame" : "at each keyframe");
  printSolves(shot);
  HandBones bones[2];  // per side
  for (const Shot::HandView& hand : shot.hands()) bones[static_cast<int>(hand.side)] = handBones(shot, hand);
  float deepest = 0;
  int deepestFrame = 0;
  std::string deepestObject;
  for (const auto& [frame, key] : framesToCheck(shot, options.everyFrame)) {
    shot.prepareFrame(frame);
    if (key >= 0) std::printf("frame %d (key %d, %.6g s)\n", frame, key, frame / fps);
    else std::printf("frame %d (%.6g s)\n", frame, frame / fps);
    std::vector<grasp::Solid> solids;
    for (std::size_t o = 0; o < program.objects.size(); ++o) solids.push_back(grasp::makeSolid(shot.objectModels()[o], shot.objectTransforms()[o]));
    const PlacedObjects placed = placeObjects(shot);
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
      printNearestFacets(shot, hand, bones[static_cast<int>(hand.side)], placed);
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
