// SPDX-License-Identifier: MIT
// The kinetrack command-line tool: thin wrappers over the library.
#include <kinetrack/build_config.h>
#include <kinetrack/core/error.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/geometry/body.h>
#include <kinetrack/io/metafile.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.h"

namespace fs = std::filesystem;
using namespace kinetrack;

namespace {

void PrintBody(const Body &body) {
  const Eigen::Vector3f size = body.mesh().Bounds().sizes();
  std::printf(
      "%-16s %7zu vertices %7zu triangles  %.3f x %.3f x %.3f m  diameter %.3f "
      "m  "
      "body_id %d region_id %d\n",
      body.name().c_str(), body.mesh().vertices.size(),
      body.mesh().triangles.size(), size.x(), size.y(), size.z(),
      body.maximum_body_diameter(), body.body_id(), body.region_id());
}

int RunBody(const fs::path &metafile, const std::string &name) {
  const std::string body_name = name.empty() ? metafile.stem().string() : name;
  const auto body = Body::FromMetafile(body_name, metafile);
  PrintBody(*body);
  return 0;
}

int RunDemo(const fs::path &objects_dir) {
  if (!fs::is_directory(objects_dir))
    throw Error(
        "objects directory not found; run scripts/demo, which extracts real "
        "meshes from sweethome3d-furniture",
        objects_dir);
  std::printf("kinetrack %s demo: loading the real meshes in %s\n",
              KINETRACK_VERSION, objects_dir.string().c_str());
  int n_bodies = 0;
  std::vector<fs::path> objs;
  for (const auto &entry : fs::directory_iterator(objects_dir)) {
    const fs::path obj =
        entry.path() / (entry.path().filename().string() + ".obj");
    if (fs::exists(obj)) objs.push_back(obj);
  }
  std::sort(objs.begin(), objs.end());
  for (const fs::path &obj : objs) {
    Body::Options options;
    options.geometry_path = obj;
    const auto start = std::chrono::steady_clock::now();
    Body body(obj.stem().string(), options, /*load_textures=*/true);
    const double ms = std::chrono::duration<double, std::milli>(
                          std::chrono::steady_clock::now() - start)
                          .count();
    PrintBody(body);
    std::printf("%-16s loaded with textures in %.1f ms\n", "", ms);
    ++n_bodies;
  }
  if (n_bodies == 0)
    throw Error("no <name>/<name>.obj meshes found", objects_dir);
  std::printf(
      "demo: %d bodies loaded. Tracking arrives with the tracker issues.\n",
      n_bodies);
  return 0;
}

}  // namespace

int main(int argc, char **argv) {
  CLI::App app{
      "kinetrack: track rigid objects and kinematic structures in color and "
      "depth "
      "images, given their meshes"};
  app.require_subcommand(1);
  std::string log_level = "info";
  app.add_option("--log-level", log_level,
                 "debug, info, warning, error or off");
  app.set_version_flag("--version",
                       std::string("kinetrack ") + KINETRACK_VERSION);

  fs::path body_metafile;
  std::string body_name;
  CLI::App *body = app.add_subcommand(
      "body", "load a Body metafile and print its mesh statistics");
  body->add_option("metafile", body_metafile, "Body metafile (.yaml)")
      ->required();
  body->add_option("--name", body_name,
                   "entry name (for INFER_FROM_NAME); default: file stem");

  cli::TrackArguments track_arguments;
  CLI::App *track = app.add_subcommand(
      "track", "run the tracker a configuration file describes");
  track
      ->add_option("config", track_arguments.config,
                   "configuration file (.yaml, M3T format)")
      ->required();
  track->add_flag("--headless", track_arguments.headless, "never open windows");
  track->add_option("--frames", track_arguments.frames, "stop after N frames");
  track->add_option("--poses", track_arguments.poses,
                    "write poses as JSON lines to this file ('-': stdout)");
  track->add_option(
      "--save-overlays", track_arguments.save_overlays,
      "write images with the estimate overlaid to this directory");
  CLI::App *schema = app.add_subcommand(
      "schema", "print every configuration class and key (Markdown)");

  fs::path objects_dir = "data/objects";
  CLI::App *demo =
      app.add_subcommand("demo", "the main job on data the project generates");
  demo->add_option("--objects", objects_dir,
                   "directory of extracted real meshes");

  CLI11_PARSE(app, argc, argv);
  LogLevel level;
  if (!ParseLogLevel(log_level, &level)) {
    std::fprintf(
        stderr,
        "kinetrack: --log-level must be debug, info, warning, error or off\n");
    return 2;
  }
  SetLogLevel(level);

  try {
    if (*body) return RunBody(body_metafile, body_name);
    if (*track) return cli::RunTrack(track_arguments);
    if (*schema) return cli::RunSchema();
    if (*demo) return RunDemo(objects_dir);
  } catch (const Error &error) {
    std::fprintf(stderr, "kinetrack: error: %s\n", error.what());
    return 1;
  } catch (const std::exception &error) {
    std::fprintf(stderr, "kinetrack: unexpected error: %s\n", error.what());
    return 1;
  }
  return 0;
}
