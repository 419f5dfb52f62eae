// handfactory facets SCRIPT OBJECT: an object's facets, numbered as AUTO_* counts them, with their
// centres, unit normals and areas where the script puts the object at a frame.
#include "app/commands.h"
#include "shot/shot.h"
#include "grasp/intersection.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace hf::app {

namespace {

// A float as JSON shows it: to the 9 digits that give the same float back, not the 17 of the double
// it widens to (0.1f is 0.100000001, not 0.10000000149011612).
double shortest(float value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", value);
  return std::strtod(text, nullptr);
}

}  // namespace

int runFacets(const FacetsOptions& options) {
  if (options.format != "table" && options.format != "json") {
    std::fprintf(stderr, "handfactory: error: --format must be table or json, got '%s'\n", options.format.c_str());
    return kExitUsage;
  }
  const std::unique_ptr<shot::LoadedShot> loaded = shot::loadShot(options.script, options.limits);
  const std::string messages = loaded->diagnostics.format(loaded->sources);
  if (!messages.empty()) std::fputs(messages.c_str(), stderr);
  // The shot's own errors (an AUTO_* that failed, say) do not hide the objects' facets: finding the
  // right facet is what this command is for.
  if (!loaded->shot) {
    std::fprintf(stderr, "%s: %d error%s\n", options.script.c_str(), loaded->diagnostics.errorCount(), loaded->diagnostics.errorCount() == 1 ? "" : "s");
    return kExitFailure;
  }
  shot::Shot& shot = *loaded->shot;
  const script::Program& program = shot.program();
  const int object = program.findObject(options.object);
  if (object < 0) {
    std::string names;
    for (const script::ObjectDecl& o : program.objects) names += (names.empty() ? "" : ", ") + o.name;
    std::fprintf(stderr, "%s: no OBJECT named '%s' (%s)\n", options.script.c_str(), options.object.c_str(),
                 names.empty() ? "the script has no objects" : ("its objects: " + names).c_str());
    return kExitFailure;
  }
  const script::ObjectDecl& decl = program.objects[static_cast<std::size_t>(object)];
  const mesh::Model& model = shot.objectModels()[static_cast<std::size_t>(object)];
  if (model.meshes.empty()) {
    std::fprintf(stderr, "%s: OBJECT %s did not load (the error above)\n", options.script.c_str(), decl.name.c_str());
    return kExitFailure;
  }
  const int frame = options.frame >= 0 ? options.frame : shot.timeline().frameRange().first;
  shot.prepareFrame(frame);
  const grasp::Solid solid = grasp::makeSolid(model, shot.objectTransforms()[static_cast<std::size_t>(object)]);
  const std::size_t facets = solid.indices.size() / 3;
  const double time = frame / shot.timeline().fps();

  struct Facet {
    Vec3f centre, normal;  // the normal (0, 0, 0) for a facet without area
    float area;            // square metres
  };
  auto facetAt = [&](std::size_t t) {
    const Vec3f a = solid.positions[solid.indices[3 * t]], b = solid.positions[solid.indices[3 * t + 1]], c = solid.positions[solid.indices[3 * t + 2]];
    const Vec3f cross = (b - a) % (c - a);
    const float length = cross.length();
    return Facet{(a + b + c) / 3.0f, length > 0 ? cross / length : Vec3f(0, 0, 0), 0.5f * length};
  };
  if (options.format == "json") {
    nlohmann::ordered_json out;
    out["script"] = options.script;
    out["object"] = decl.name;
    out["frame"] = frame;
    out["time"] = time;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (std::size_t t = 0; t < facets; ++t) {
      const Facet f = facetAt(t);
      list.push_back({{"facet", t},
                      {"centre", {shortest(f.centre.x), shortest(f.centre.y), shortest(f.centre.z)}},
                      {"normal", {shortest(f.normal.x), shortest(f.normal.y), shortest(f.normal.z)}},
                      {"area", shortest(f.area)}});
    }
    out["facets"] = std::move(list);
    std::printf("%s\n", out.dump(2).c_str());
    return kExitOk;
  }
  std::printf("# %s at frame %d (%.6g s): %zu facets, in the world (metres); area in mm2\n", decl.name.c_str(), frame, time, facets);
  std::printf("# facet   centre x y z                      normal x y z                area\n");
  for (std::size_t t = 0; t < facets; ++t) {
    const Facet f = facetAt(t);
    std::printf("%7zu   %9.6f %9.6f %9.6f   %7.4f %7.4f %7.4f   %10.3f\n", t, f.centre.x, f.centre.y, f.centre.z, f.normal.x, f.normal.y, f.normal.z,
                f.area * 1e6);
  }
  return kExitOk;
}

}  // namespace hf::app
