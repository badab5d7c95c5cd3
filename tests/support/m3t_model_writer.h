// SPDX-License-Identifier: MIT
// Writes kinetrack models in the layout of M3T's model files (see
// src/model/m3t_model_file.h), as M3T itself would for the same views: the
// test-side counterpart of the importer. Views are written in reverse order
// (M3T orders them differently from kinetrack) with M3T's 30 depth offsets
// per point and its camera-to-body orientation.
#ifndef KINETRACK_TESTS_SUPPORT_M3T_MODEL_WRITER_H_
#define KINETRACK_TESTS_SUPPORT_M3T_MODEL_WRITER_H_

#include <kinetrack/geometry/body.h>
#include <kinetrack/io/binary_file.h>
#include <kinetrack/model/depth_model.h>
#include <kinetrack/model/region_model.h>

#include <filesystem>

namespace kinetrack::testing {

inline void WriteM3TModelHeader(BinaryWriter *w, char type, int version,
                                const ModelOptions &o) {
  w->Write<char>(type);
  w->Write<int32_t>(version);
  w->Write<float>(o.sphere_radius);
  w->Write<int32_t>(o.n_divides);
  w->Write<int32_t>(o.n_points);
  w->Write<float>(o.max_radius_depth_offset);
  w->Write<float>(o.stride_depth_offset);
  w->Write<bool>(o.use_random_seed);
  w->Write<int32_t>(o.view_size());
}

inline void WriteM3TBodyData(BinaryWriter *w, const Body &body) {
  const Body::Options &o = body.options();
  w->Write(o.geometry_path.string());
  w->Write<float>(o.geometry_unit_in_meter);
  w->Write<bool>(o.geometry_counterclockwise);
  w->Write<bool>(o.geometry_enable_culling);
  w->Write<float>(body.maximum_body_diameter());
  const Eigen::Matrix4f pose = o.geometry2body_pose.matrix();
  for (int i = 0; i < 16; ++i) w->Write<float>(pose(i % 4, i / 4));
}

// M3T pads unused offsets; the value there is never read.
inline void WriteM3TOffsets(BinaryWriter *w, const std::vector<uint8_t> &offsets,
                            float quantum, size_t point, int n) {
  for (int i = 0; i < 30; ++i)
    w->Write<float>(i < n ? quantum * offsets[point * n + i] : 65.535f);
}

// The views, reversed, each point as center, normal, `write_extra(point)`
// and 30 offsets, then the orientation and `area(view)`.
template <typename Model, typename WriteExtra, typename Area>
void WriteM3TViews(BinaryWriter *w, const Model &model, WriteExtra write_extra,
                   Area area) {
  const auto &views = model.views();
  w->Write<uint64_t>(views.size());
  const int n = model.n_depth_offsets();
  for (auto view = views.rbegin(); view != views.rend(); ++view) {
    for (size_t p = 0; p < view->data_points.size(); ++p) {
      const auto &point = view->data_points[p];
      for (int c = 0; c < 3; ++c) w->Write<float>(point.center_f_body[c]);
      for (int c = 0; c < 3; ++c) w->Write<float>(point.normal_f_body[c]);
      write_extra(point);
      WriteM3TOffsets(w, view->depth_offsets, model.depth_offset_quantum(), p,
                      n);
    }
    for (int c = 0; c < 3; ++c) w->Write<float>(-view->orientation[c]);
    w->Write<float>(area(*view));
  }
}

inline void WriteM3TRegionModelFile(const std::filesystem::path &path,
                                    const RegionModel &model) {
  BinaryWriter w;
  WriteM3TModelHeader(&w, 'r', 10, model.options());
  WriteM3TBodyData(&w, model.body());
  for (int group = 0; group < 5; ++group) w.Write<uint64_t>(0);  // related
  WriteM3TViews(
      &w, model,
      [&](const RegionModel::DataPoint &point) {
        w.Write<float>(point.foreground_distance);
        w.Write<float>(point.background_distance);
      },
      [](const RegionModel::View &view) { return view.contour_length; });
  WriteFileAtomically(path, w.buffer());
}

inline void WriteM3TDepthModelFile(const std::filesystem::path &path,
                                   const DepthModel &model) {
  BinaryWriter w;
  WriteM3TModelHeader(&w, 'd', 9, model.options());
  WriteM3TBodyData(&w, model.body());
  w.Write<uint64_t>(0);  // occlusion bodies
  WriteM3TViews(
      &w, model, [](const DepthModel::DataPoint &) {},
      [](const DepthModel::View &view) { return view.surface_area; });
  WriteFileAtomically(path, w.buffer());
}

}  // namespace kinetrack::testing

#endif  // KINETRACK_TESTS_SUPPORT_M3T_MODEL_WRITER_H_
