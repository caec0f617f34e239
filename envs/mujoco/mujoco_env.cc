#include "envs/mujoco/mujoco_env.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <mutex>

#include "core/errors.h"

#ifndef MNEMO_MUJOCO_ASSETS_DIR
#error "MNEMO_MUJOCO_ASSETS_DIR must be defined by the build"
#endif
#ifndef MNEMO_MUJOCO_ASSETS_FROM_BIN
#define MNEMO_MUJOCO_ASSETS_FROM_BIN "../share/mnemo/mujoco"
#endif

namespace mnemo::envs {
namespace {

// MuJoCo calls mju_user_error and expects it not to return; the default handler exits the process.
void ThrowMujocoError(const char* message) {
  throw SimulationError(std::string("MuJoCo error: ") + message);
}
void PrintMujocoWarning(const char* message) {
  std::fprintf(stderr, "MuJoCo warning: %s\n", message);
}

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ThrowMujocoError;
    mju_user_warning = PrintMujocoWarning;
  });
}

}  // namespace

namespace {

// <directory of the running executable>/MNEMO_MUJOCO_ASSETS_FROM_BIN, if that directory exists.
std::string InstalledAssetsDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  const fs::path dir = (exe.parent_path() / MNEMO_MUJOCO_ASSETS_FROM_BIN).lexically_normal();
  return fs::is_directory(dir, ec) ? dir.string() : "";
}

}  // namespace

std::string MujocoAssetsDir() {
  if (const char* dir = std::getenv("MNEMO_ASSETS_DIR"); dir != nullptr && *dir != '\0') return dir;
  static const std::string installed = InstalledAssetsDir();
  if (!installed.empty()) return installed;
  return MNEMO_MUJOCO_ASSETS_DIR;
}

std::string MujocoAssetsDirSource() {
  if (const char* dir = std::getenv("MNEMO_ASSETS_DIR"); dir != nullptr && *dir != '\0')
    return "$MNEMO_ASSETS_DIR";
  static const bool installed = !InstalledAssetsDir().empty();
  return installed ? "the installation" : "the source tree";
}

std::string ResolveMujocoXml(const std::string& xml_file) {
  namespace fs = std::filesystem;
  if (xml_file.empty()) ThrowInvalid("xml_file", "must not be empty");
  if (fs::exists(xml_file)) return fs::absolute(xml_file).lexically_normal().string();
  return (fs::path(MujocoAssetsDir()) / xml_file).lexically_normal().string();
}

std::shared_ptr<const mjModel> LoadMujocoModel(const std::string& xml_file) {
  InstallMujocoHandlers();
  const std::string path = ResolveMujocoXml(xml_file);
  static std::mutex mutex;
  static std::map<std::string, std::weak_ptr<const mjModel>> cache;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto cached = cache[path].lock()) return cached;
  if (!std::filesystem::exists(path))
    ThrowInvalid("xml_file " + path,
                 "no such file; MuJoCo assets directory: " + MujocoAssetsDir() + " (from " +
                     MujocoAssetsDirSource() +
                     "); set MNEMO_ASSETS_DIR to the directory holding the task XML files "
                     "(envs/mujoco/assets in the source tree, share/mnemo/mujoco once installed)");
  char error[1024] = "";
  mjModel* raw = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
  if (raw == nullptr) ThrowInvalid("xml_file " + path, std::string("MuJoCo: ") + error);
  std::shared_ptr<const mjModel> model(
      raw, [](const mjModel* m) { mj_deleteModel(const_cast<mjModel*>(m)); });
  cache[path] = model;
  return model;
}

MujocoEnv::MujocoEnv(std::string id, const std::string& xml_file, int frame_skip)
    : id_(std::move(id)), xml_path_(ResolveMujocoXml(xml_file)), frame_skip_(frame_skip) {
  if (frame_skip < 1)
    ThrowInvalid(id_ + " option frame_skip",
                 "must be at least 1 (got " + std::to_string(frame_skip) + ")");
  model_ = LoadMujocoModel(xml_path_);
  data_ = mj_makeData(model_.get());
  if (data_ == nullptr) throw SimulationError("MuJoCo: mj_makeData failed for " + xml_path_);
  const mjModel* m = model_.get();
  init_qpos_ = Eigen::Map<const Eigen::VectorXd>(m->qpos0, m->nq);  // qpos0, as a fresh mjData
  init_qvel_ = Eigen::VectorXd::Zero(m->nv);
  // Box(float32) with the actuators' ctrlrange (every actuator here is ctrllimited).
  Eigen::VectorXd low(m->nu), high(m->nu);
  for (int i = 0; i < m->nu; ++i) {
    low(i) = m->actuator_ctrlrange[2 * i];
    high(i) = m->actuator_ctrlrange[2 * i + 1];
  }
  action_space_ = Space::Box(low, high, DType::kFloat32);
}

MujocoEnv::~MujocoEnv() {
  if (data_ != nullptr) mj_deleteData(data_);
}

mjModel* MujocoEnv::MutableModel() {
  if (own_model_ == nullptr) {
    own_model_ = mj_copyModel(nullptr, model_.get());
    if (own_model_ == nullptr)
      throw SimulationError("MuJoCo: mj_copyModel failed for " + xml_path_);
    model_ = std::shared_ptr<const mjModel>(
        own_model_, [](const mjModel* m) { mj_deleteModel(const_cast<mjModel*>(m)); });
  }
  return own_model_;
}

Eigen::VectorXd MujocoEnv::qpos() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qpos, model_->nq);
}

Eigen::VectorXd MujocoEnv::qvel() const {
  return Eigen::Map<const Eigen::VectorXd>(data_->qvel, model_->nv);
}

Eigen::VectorXd MujocoEnv::StateVector() const {
  Eigen::VectorXd state(model_->nq + model_->nv);
  state << qpos(), qvel();
  return state;
}

void MujocoEnv::SetState(const Eigen::VectorXd& qpos, const Eigen::VectorXd& qvel) {
  if (qpos.size() != model_->nq)
    ThrowInvalid(id_ + " qpos", "expected " + std::to_string(model_->nq) + " entries (got " +
                                    std::to_string(qpos.size()) + ")");
  if (qvel.size() != model_->nv)
    ThrowInvalid(id_ + " qvel", "expected " + std::to_string(model_->nv) + " entries (got " +
                                    std::to_string(qvel.size()) + ")");
  Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = qpos;
  Eigen::Map<Eigen::VectorXd>(data_->qvel, model_->nv) = qvel;
  mj_forward(model_.get(), data_);
  // MuJoCo 2.2.2's mj_kinematics normalises free/ball-joint quaternions inside qpos; later MuJoCo
  // (and so Gymnasium, spec §0 and §17.1 item 10) normalises a copy and leaves qpos as written.
  // The kinematics above used the normalised quaternion either way; qpos keeps the written one
  // until the first integration normalises it.
  Eigen::Map<Eigen::VectorXd>(data_->qpos, model_->nq) = qpos;
}

Eigen::VectorXd MujocoEnv::Reset(std::optional<std::uint64_t> seed) {
  if (seed) rng_.Seed(*seed);
  mj_resetData(model_.get(), data_);
  ResetModel();
  return Observation();
}

StepResult MujocoEnv::Step(const Eigen::VectorXd& action) {
  ValidateAction(action_space_, action, id_);  // before anything is written
  return StepTask(action);
}

void MujocoEnv::SetUnboundedObservationSpace(int dim) {
  const double inf = std::numeric_limits<double>::infinity();
  observation_space_ = Space::Box(dim, -inf, inf, DType::kFloat64);
}

void MujocoEnv::RequireNonNegativeOption(double value, const char* name) const {
  if (!(value >= 0))
    ThrowInvalid(id_ + " option " + name, "must be >= 0 (got " + FormatNumber(value) + ")");
}

Eigen::VectorXd MujocoEnv::PlusUniformNoise(Eigen::VectorXd x, double scale) {
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += rng_.Uniform(-scale, scale);
  return x;
}

Eigen::VectorXd MujocoEnv::PlusNormalNoise(Eigen::VectorXd x, double scale) {
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += scale * rng_.Normal();
  return x;
}

double SurviveReward(int version,
                     bool healthy,
                     bool terminate_when_unhealthy,
                     double healthy_reward) {
  const bool pays = version >= 5 ? healthy : (healthy || terminate_when_unhealthy);
  return pays ? healthy_reward : 0.0;
}

void MujocoEnv::DoSimulation(const Eigen::VectorXd& action) {
  Eigen::Map<Eigen::VectorXd>(data_->ctrl, model_->nu) = action;  // raw, unclipped
  for (int i = 0; i < frame_skip_; ++i) mj_step(model_.get(), data_);
  mj_rnePostConstraint(model_.get(), data_);  // cfrc_ext of the last internal evaluation
}

}  // namespace mnemo::envs
