// handfactory check --contacts: what the AUTO_* solved, where a grasp penetrates its object (both
// ways: the hand in the object and the object in the hand; and objects in each other), each
// fingertip's and bone's nearest facet of every object nearby, and each held object's contacts and
// force-closure quality (grasp_report.cpp, which also writes --format json).
#include "app/commands.h"
#include "app/grasp_report.h"
#include "shot/shot.h"
#include "grasp/intersection.h"
#include "grasp/penetration.h"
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

// Penetration both ways (grasp/penetration.h) over the frames of one check, per frame and per pair
// of surfaces: each hand's skin and nails against every object, and every object against every
// other; with the deepest of each way and of all for the summary and --max-depth.
class PenetrationReport {
 public:
  PenetrationReport(shot::Shot& shot, const CheckOptions& options) : shot_(shot), options_(options), objects_(shot.program().objects.size()) {}

  // After shot.prepareFrame(frame): the objects' indices rebuilt where they moved.
  void beginFrame(int frame) {
    frame_ = frame;
    frameDeepest_ = 0;
    ++frames_;
    for (std::size_t o = 0; o < objects_.size(); ++o) {
      ObjectIndex& object = objects_[o];
      if (object.index && object.at == shot_.objectTransforms()[o]) continue;
      const grasp::Solid solid = grasp::makeSolid(shot_.objectModels()[o], shot_.objectTransforms()[o]);
      object.index = std::make_unique<grasp::SurfaceIndex>(shot_.device(), solid.positions, solid.indices);
      object.at = shot_.objectTransforms()[o];
    }
  }

  // A hand's skin and nails against every object, both ways.
  void hand(const shot::Shot::HandView& hand) {
    const std::string side(script::kSideNames[static_cast<int>(hand.side)]);
    HandIndices& indices = hands_[static_cast<int>(hand.side)];
    refit(indices.skin, hand.positions, hand.model->skin);
    refit(indices.nails, hand.nails, hand.model->nails);
    for (std::size_t o = 0; o < objects_.size(); ++o) {
      const grasp::SurfaceIndex& object = *objects_[o].index;
      if (object.facetCount() == 0) continue;
      const std::string& name = shot_.program().objects[o].name;
      // The skin's vertices inside the object (depth: to the object's surface), with per bone
      // (each vertex's nearest segment at rest) its deepest vertex and the facet nearest to it:
      // what to move, or which vertex and facet to give an AUTO_* command instead.
      const std::vector<grasp::VertexDepth> inside = grasp::verticesInside(object, hand.positions);
      if (!inside.empty()) {
        printVertices(side + " skin in " + name, inside, "vertex");
        const jld::SegmentSet segments = jld::handSegments(shot_.skeleton(), hand.side);
        std::vector<const grasp::VertexDepth*> deepestOfBone(segments.segments.size(), nullptr);
        for (const grasp::VertexDepth& p : inside) {
          const int segment = jld::nearestSegment(shot_.skeleton(), segments, hand.model->skin.positions[p.vertex]);
          if (segment < 0) continue;
          const grasp::VertexDepth*& d = deepestOfBone[static_cast<std::size_t>(segment)];
          if (!d || p.depth > d->depth) d = &p;
        }
        for (std::size_t g = 0; g < segments.segments.size(); ++g) {
          if (!deepestOfBone[g]) continue;
          const jld::Segment& seg = segments.segments[g];
          const std::vector<skeleton::SkeletonJoint>& joints = shot_.skeleton().joints;
          std::printf("    bone %s to %s: %.3f mm (vertex %u, nearest facet %u)\n", joints[static_cast<std::size_t>(seg.proximal)].name.c_str(),
                      joints[static_cast<std::size_t>(seg.distal)].name.c_str(), deepestOfBone[g]->depth * 1000.0, deepestOfBone[g]->vertex,
                      deepestOfBone[g]->facet);
        }
        if (options_.vertices)
          for (const grasp::VertexDepth& p : inside) std::printf("      vertex %u: %.3f mm\n", p.vertex, p.depth * 1000.0);
        offer(handInObject_, inside, side + " skin in " + name);
      }
      // The object's surface inside the skin (its edges, a thin blade; depth: to the skin's surface).
      if (indices.skin) printSurface(name + " in " + side + " skin", name, grasp::surfaceInside(object, *indices.skin), *indices.skin, "skin vertex");
      // The nails, both ways.
      if (indices.nails) {
        const std::vector<grasp::VertexDepth> nails = grasp::verticesInside(object, hand.nails);
        if (!nails.empty()) {
          printVertices(side + " nails in " + name, nails, "nail vertex");
          offer(handInObject_, nails, side + " nails in " + name);
        }
        printSurface(name + " in " + side + " nails", name, grasp::surfaceInside(object, *indices.nails), *indices.nails, "nail vertex");
      }
    }
  }

  // Every object's surface inside every other.
  void objects() {
    const script::Program& program = shot_.program();
    for (std::size_t a = 0; a < objects_.size(); ++a)
      for (std::size_t b = 0; b < objects_.size(); ++b) {
        if (a == b || objects_[a].index->facetCount() == 0 || objects_[b].index->facetCount() == 0) continue;
        const grasp::SurfaceDepth in = grasp::surfaceInside(*objects_[a].index, *objects_[b].index);
        if (in.facets == 0) continue;
        const std::string pair = program.objects[a].name + " in " + program.objects[b].name;
        std::printf("  %s: %u facet%s inside, deepest %.3f mm (%s facet %u, nearest %s facet %u)\n", pair.c_str(), in.facets, in.facets == 1 ? "" : "s",
                    in.depth * 1000.0, program.objects[a].name.c_str(), in.facet, program.objects[b].name.c_str(), in.solidFacet);
        offer(objectInObject_, in.depth, pair);
      }
  }

  // An object where this frame put it (for the nearest-facet listing), after beginFrame.
  const grasp::SurfaceIndex& object(std::size_t o) const { return *objects_[o].index; }

  void endFrame() {
    if (frameDeepest_ * 1000.0 > 1.0) ++framesOverOneMillimetre_;
    if (options_.maxDepth >= 0 && frameDeepest_ * 1000.0 > options_.maxDepth) ++framesOverMaxDepth_;
  }

  // The deepest of all and the summary; kExitFailure past --max-depth.
  // `notForceClosure`: how many grasps printGrasps warned about (its return value).
  int finish(int notForceClosure) const {
    if (overall_.depth > 0) std::printf("deepest: %.3f mm, %s at frame %d\n", overall_.depth * 1000.0, overall_.pair.c_str(), overall_.frame);
    else std::printf("deepest: nothing inside anything\n");
    std::printf("summary: %d frame%s; hand in object %s; object in hand %s; object in object %s; frames deeper than 1 mm: %d; grasps not "
                "force closure: %d\n",
                frames_, frames_ == 1 ? "" : "s", handInObject_.text().c_str(), objectInHand_.text().c_str(), objectInObject_.text().c_str(),
                framesOverOneMillimetre_, notForceClosure);
    if (options_.maxDepth >= 0 && overall_.depth * 1000.0 > options_.maxDepth) {
      std::fprintf(stderr, "%s: %s is %.3f mm deep at frame %d (%d frame%s past the limit), deeper than --max-depth %.3f mm\n", options_.script.c_str(),
                   overall_.pair.c_str(), overall_.depth * 1000.0, overall_.frame, framesOverMaxDepth_, framesOverMaxDepth_ == 1 ? "" : "s",
                   options_.maxDepth);
      return kExitFailure;
    }
    return kExitOk;
  }

 private:
  struct Deepest {
    float depth = 0;   // metres; 0: nothing inside
    int frame = 0;
    std::string pair;  // "APPLE in RIGHT skin"
    std::string text() const {
      if (depth <= 0) return "none";
      char text[200];
      std::snprintf(text, sizeof text, "%.3f mm (%s, frame %d)", depth * 1000.0, pair.c_str(), frame);
      return text;
    }
  };
  // Embree indices kept across frames: a hand's refitted as it deforms, an object's rebuilt when it
  // moves.
  struct HandIndices {
    std::unique_ptr<grasp::SurfaceIndex> skin, nails;
  };
  struct ObjectIndex {
    std::unique_ptr<grasp::SurfaceIndex> index;
    Mat44f at;
  };

  void refit(std::unique_ptr<grasp::SurfaceIndex>& index, std::span<const Vec3f> positions, const mesh::TriangleMesh& rest) {
    if (index) index->update(positions);
    else if (!rest.indices.empty() && positions.size() == rest.positions.size())
      index = std::make_unique<grasp::SurfaceIndex>(shot_.device(), std::vector<Vec3f>(positions.begin(), positions.end()), rest.indices, true);
  }

  void offer(Deepest& way, float depth, const std::string& pair) {
    if (depth > way.depth) way = {depth, frame_, pair};
    if (depth > overall_.depth) overall_ = {depth, frame_, pair};
    frameDeepest_ = std::max(frameDeepest_, depth);
  }
  void offer(Deepest& way, const std::vector<grasp::VertexDepth>& inside, const std::string& pair) {
    for (const grasp::VertexDepth& v : inside) offer(way, v.depth, pair);
  }

  static void printVertices(const std::string& pair, const std::vector<grasp::VertexDepth>& inside, const char* vertex) {
    const grasp::VertexDepth& worst = *std::max_element(inside.begin(), inside.end(), [](const auto& a, const auto& b) { return a.depth < b.depth; });
    std::printf("  %s: %zu vert%s inside, deepest %.3f mm (%s %u, nearest facet %u)\n", pair.c_str(), inside.size(), inside.size() == 1 ? "ex" : "ices",
                worst.depth * 1000.0, vertex, worst.vertex, worst.facet);
  }

  // An object's part inside a hand surface, naming the hand's vertex nearest to its deepest point.
  void printSurface(const std::string& pair, const std::string& object, const grasp::SurfaceDepth& in, const grasp::SurfaceIndex& hand, const char* vertex) {
    if (in.facets == 0) return;
    std::uint32_t nearest = hand.indices()[3 * in.solidFacet];
    for (int k = 1; k < 3; ++k) {
      const std::uint32_t v = hand.indices()[3 * in.solidFacet + k];
      if ((hand.positions()[v] - in.point).length() < (hand.positions()[nearest] - in.point).length()) nearest = v;
    }
    std::printf("  %s: %u facet%s inside, deepest %.3f mm (%s facet %u, nearest %s %u)\n", pair.c_str(), in.facets, in.facets == 1 ? "" : "s",
                in.depth * 1000.0, object.c_str(), in.facet, vertex, nearest);
    offer(objectInHand_, in.depth, pair);
  }

  shot::Shot& shot_;
  const CheckOptions& options_;
  std::vector<ObjectIndex> objects_;
  HandIndices hands_[2];  // per script::Side
  Deepest handInObject_, objectInHand_, objectInObject_, overall_;
  int frame_ = 0, frames_ = 0, framesOverOneMillimetre_ = 0, framesOverMaxDepth_ = 0;
  float frameDeepest_ = 0;
};

// What each AUTO_* solved (or that it did not: its error is printed above), one line each.
void printSolves(const shot::Shot& shot) {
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
    // The patch vertex that met the plane, when it is not the named one.
    char leading[96] = "";
    if (c->leading != c->vertex)
      std::snprintf(leading, sizeof leading, "; its patch's vertex %u leads, at %.3f mm", c->leading, c->leadingDistance * 1000.0);
    std::printf("  %s: solved %s at key %d: %.3f degrees, vertex %u at %.3f mm from facet %d of %s (%.3f mm from the facet itself, nearest "
                "facet %ld at %.3f mm; a patch of %zu vertices%s), %d halvings%s\n",
                where.c_str(), script::jointName(solve.joint).c_str(), solve.key, c->angle, c->vertex, c->distance * 1000.0, solve.facet,
                solve.object.c_str(), c->trueDistance * 1000.0, c->nearestFacet, c->nearestFacetDistance * 1000.0, c->patchSize, leading, c->steps,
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
HandBones handBones(const shot::Shot& shot, const shot::Shot::HandView& hand) {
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

// Per fingertip (one line each) and per bone (a line for each bone near anything), the nearest facet
// of every object within kNearbyDistance: its distance (negative: the vertex is inside the object),
// and for a bone the vertex of it nearest to that object. A bone's vertex nearest to the surface
// may be just inside it; a bone's deepest vertex is in the penetration lines.
void printNearestFacets(const shot::Shot& shot, const shot::Shot::HandView& hand, const HandBones& bones, const PenetrationReport& objects) {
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
    for (std::size_t o = 0; o < program.objects.size(); ++o) {
      const grasp::SurfaceIndex& object = objects.object(o);
      if (object.facetCount() == 0) continue;
      float best = kNearbyDistance;
      Near near{o, -1, 0, 0};
      for (std::uint32_t v : vertices) {
        // Within the best so far: Embree visits only the few boxes that could beat it.
        const grasp::SurfaceIndex::Closest closest = object.closest(hand.positions[v], best);
        if (closest.distance <= best && (near.facet < 0 || closest.distance < best)) {
          best = closest.distance;
          near = {o, static_cast<long>(closest.facet), closest.distance, v};
        }
      }
      if (near.facet < 0) continue;
      if (object.inside(hand.positions[near.vertex])) near.distance = -near.distance;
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

std::vector<std::pair<int, int>> checkFrames(const shot::Shot& shot, bool everyFrame) {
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

int strictContactStatus(const shot::Shot& shot, const CheckOptions& options) {
  int off = 0;
  for (const grasp::ContactResult& c : shot.contacts()) off += c.offFacet ? 1 : 0;
  if (off == 0) return kExitOk;
  std::fprintf(stderr, "%s: %d AUTO_* solve%s off %s facet (--strict)\n", options.script.c_str(), off, off == 1 ? " ends" : "s end",
               off == 1 ? "its" : "their");
  return kExitFailure;
}

int reportContacts(shot::Shot& shot, const CheckOptions& options) {
  if (options.format == "json") return reportContactsJson(shot, options);
  const double fps = shot.timeline().fps();
  std::printf("contacts in %s (%s)\n", options.script.c_str(), options.everyFrame ? "every frame" : "at each keyframe");
  printSolves(shot);
  HandBones bones[2];  // per side
  for (const shot::Shot::HandView& hand : shot.hands()) bones[static_cast<int>(hand.side)] = handBones(shot, hand);
  PenetrationReport penetration(shot, options);
  for (const auto& [frame, key] : checkFrames(shot, options.everyFrame)) {
    shot.prepareFrame(frame);
    if (key >= 0) std::printf("frame %d (key %d, %.6g s)\n", frame, key, frame / fps);
    else std::printf("frame %d (%.6g s)\n", frame, frame / fps);
    penetration.beginFrame(frame);
    for (const shot::Shot::HandView& hand : shot.hands()) {
      if (hand.posed) penetration.hand(hand);
      printNearestFacets(shot, hand, bones[static_cast<int>(hand.side)], penetration);
    }
    penetration.objects();
    penetration.endFrame();
  }
  const int notForceClosure = printGrasps(shot);
  return penetration.finish(notForceClosure);
}

}  // namespace hf::app
