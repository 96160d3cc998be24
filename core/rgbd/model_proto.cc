#include "core/rgbd/model_proto.h"

#include "absl/strings/str_cat.h"
#include "core/rgbd/params.h"

namespace percept::rgbd {
namespace {

void VocabularyToProto(const Vocabulary& v, v1::RgbdVocabulary* m) {
  m->set_dim(static_cast<uint32_t>(v.dim()));
  for (int w = 0; w < v.words(); ++w) {
    const float* row = v.codebook.ptr<float>(w);
    m->mutable_codebook()->Add(row, row + v.dim());
  }
  m->mutable_word_class()->Add(v.word_class.begin(), v.word_class.end());
}

absl::StatusOr<Vocabulary> VocabularyFromProto(const v1::RgbdVocabulary& m, const char* name) {
  const int words = m.word_class_size();
  if (m.dim() == 0 || words == 0 ||
      static_cast<size_t>(m.codebook_size()) != static_cast<size_t>(words) * m.dim()) {
    return absl::InvalidArgumentError(absl::StrCat("rgbd_mrf.", name, ": codebook size ",
                                                   m.codebook_size(), " is not words ", words,
                                                   " x dim ", m.dim()));
  }
  Vocabulary v;
  v.codebook.create(words, static_cast<int>(m.dim()), CV_32F);
  std::copy(m.codebook().begin(), m.codebook().end(), v.codebook.ptr<float>(0));
  for (int32_t c : m.word_class()) {
    if (c < 0 || c >= kNumClasses) {
      return absl::InvalidArgumentError(absl::StrCat("rgbd_mrf.", name, ": word class ", c));
    }
    v.word_class.push_back(c);
  }
  for (int w = 0; w < words; ++w) {
    for (int k = 0; k < v.dim(); ++k) {
      if (!std::isfinite(v.codebook.at<float>(w, k))) {
        return absl::InvalidArgumentError(absl::StrCat("rgbd_mrf.", name, ": non-finite word"));
      }
    }
  }
  return v;
}

}  // namespace

void MrfToProto(const MrfModel& model, v1::RgbdMrfParams* m) {
  m->set_version(kMrfProtoVersion);
  for (const auto& [k, v] : MrfOptionsMap(model.options)) (*m->mutable_options())[k] = v;
  VocabularyToProto(model.appearance, m->mutable_appearance());
  VocabularyToProto(model.shape, m->mutable_shape());
  m->mutable_appearance_cost()->Add(model.appearance_cost.begin(), model.appearance_cost.end());
  m->mutable_shape_cost()->Add(model.shape_cost.begin(), model.shape_cost.end());
  for (const auto& mean : model.position_mean)
    m->mutable_position_mean()->Add(mean.data(), mean.data() + 2);
  for (const auto& cov : model.position_cov) {
    for (int r = 0; r < 2; ++r)
      for (int c = 0; c < 2; ++c) m->add_position_cov(cov(r, c));
  }
  m->mutable_prior_cost()->Add(model.prior_cost.begin(), model.prior_cost.end());
  m->set_edge_bins(static_cast<uint32_t>(model.edge_bins));
  m->mutable_pair_cost()->Add(model.pair_cost.begin(), model.pair_cost.end());
  m->set_regions_trained(static_cast<uint32_t>(model.regions_trained));
  m->mutable_baseline_cost()->Add(model.baseline_cost.begin(), model.baseline_cost.end());
}

absl::StatusOr<MrfModel> MrfFromProto(const v1::RgbdMrfParams& m) {
  if (m.version() != kMrfProtoVersion) {
    return absl::InvalidArgumentError(
        absl::StrCat("rgbd_mrf.version: ", m.version(), ", expected ", kMrfProtoVersion));
  }
  MrfModel model;
  OptionMap options(m.options().begin(), m.options().end());
  if (auto st = SetMrfOptions(options, &model.options); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("rgbd_mrf.options: ", st.message()));
  }
  auto a = VocabularyFromProto(m.appearance(), "appearance");
  if (!a.ok()) return a.status();
  auto s = VocabularyFromProto(m.shape(), "shape");
  if (!s.ok()) return s.status();
  model.appearance = *std::move(a);
  model.shape = *std::move(s);
  model.appearance_cost.assign(m.appearance_cost().begin(), m.appearance_cost().end());
  model.shape_cost.assign(m.shape_cost().begin(), m.shape_cost().end());
  model.prior_cost.assign(m.prior_cost().begin(), m.prior_cost().end());
  if (m.position_mean_size() != 2 * kNumClasses || m.position_cov_size() != 4 * kNumClasses) {
    return absl::InvalidArgumentError("rgbd_mrf: position Gaussians of the wrong size");
  }
  for (int l = 0; l < kNumClasses; ++l) {
    model.position_mean.emplace_back(m.position_mean(2 * l), m.position_mean(2 * l + 1));
    Eigen::Matrix2d cov;
    cov << m.position_cov(4 * l), m.position_cov(4 * l + 1), m.position_cov(4 * l + 2),
        m.position_cov(4 * l + 3);
    model.position_cov.push_back(cov);
  }
  model.edge_bins = static_cast<int>(m.edge_bins());
  model.pair_cost.assign(m.pair_cost().begin(), m.pair_cost().end());
  model.regions_trained = static_cast<int>(m.regions_trained());
  model.baseline_cost.assign(m.baseline_cost().begin(), m.baseline_cost().end());
  if (auto st = ValidateModel(model); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("rgbd_mrf: ", st.message()));
  }
  return model;
}

void GeometricToProto(const GeometricOptions& options, v1::GeometricParams* m) {
  for (const auto& [k, v] : GeometricOptionsMap(options)) (*m->mutable_options())[k] = v;
}

absl::StatusOr<GeometricOptions> GeometricFromProto(const v1::GeometricParams& m) {
  GeometricOptions o;
  OptionMap options(m.options().begin(), m.options().end());
  if (auto st = SetGeometricOptions(options, &o); !st.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("geometric.options: ", st.message()));
  }
  return o;
}

}  // namespace percept::rgbd
