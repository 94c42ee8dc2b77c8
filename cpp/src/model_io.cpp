#include "telesar/model_io.hpp"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace telesar {
namespace {

constexpr const char* kArmFileMagic = "telesar_arm";
constexpr int kArmFileVersion = 1;

// Numbers with 17 significant digits: the exact double back on reading.
std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

void put(std::ostream& out, const char* key, const Matrix3d& R, const Vector3d& p) {
  out << key;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out << ' ' << exact(R(r, c));
  for (int k = 0; k < 3; ++k) out << ' ' << exact(p[k]);
  out << '\n';
}

// Reads "key v1 ... vn" lines in order; errors name the line.
class Reader {
 public:
  explicit Reader(std::istream& in) : in_(in) {}

  std::vector<std::string> line(const char* key, size_t values) {
    std::string text;
    do {
      if (!std::getline(in_, text)) fail(std::string("expected '") + key + "', got the end of the file");
      ++number_;
    } while (text.find_first_not_of(" \t\r") == std::string::npos);
    std::istringstream words(text);
    std::string word;
    std::vector<std::string> tokens;
    while (words >> word) tokens.push_back(word);
    if (tokens[0] != key) fail(std::string("expected '") + key + "', got '" + tokens[0] + "'");
    if (tokens.size() != values + 1)
      fail(std::string("'") + key + "' needs " + std::to_string(values) + " value(s), got " +
           std::to_string(tokens.size() - 1));
    tokens.erase(tokens.begin());
    return tokens;
  }

  double number(const std::string& token) {
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (token.empty() || *end != '\0') fail("'" + token + "' is not a number");
    return v;
  }

  double scalar(const char* key) { return number(line(key, 1)[0]); }

  Vector3d vec3(const char* key) {
    const std::vector<std::string> t = line(key, 3);
    return {number(t[0]), number(t[1]), number(t[2])};
  }

  Matrix3d mat3(const char* key) {
    const std::vector<std::string> t = line(key, 9);
    Matrix3d M;
    for (int k = 0; k < 9; ++k) M(k / 3, k % 3) = number(t[static_cast<size_t>(k)]);
    return M;
  }

  Pose pose(const char* key) {
    const std::vector<std::string> t = line(key, 12);
    Pose X;
    for (int k = 0; k < 9; ++k) X.R(k / 3, k % 3) = number(t[static_cast<size_t>(k)]);
    for (int k = 0; k < 3; ++k) X.p[k] = number(t[static_cast<size_t>(9 + k)]);
    return X;
  }

  int integer(const char* key) {
    const double v = scalar(key);
    if (v != static_cast<double>(static_cast<int>(v))) fail(std::string("'") + key + "' must be an integer");
    return static_cast<int>(v);
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw std::invalid_argument("arm model line " + std::to_string(number_) + ": " + what);
  }

 private:
  std::istream& in_;
  int number_ = 0;
};

}  // namespace

void write_arm_model(std::ostream& out, const ArmModel& model) {
  // Refuse before writing anything: a name must be one word.
  for (const Link& l : model.links())
    if (l.joint_name.empty() || l.joint_name.find_first_of(" \t\r\n") != std::string::npos)
      throw std::invalid_argument("joint name '" + l.joint_name + "' cannot be written: it must be one word");
  out << kArmFileMagic << ' ' << kArmFileVersion << '\n';
  out << "dof " << model.dof() << '\n' << "tool_link " << model.tool_link() << '\n';
  put(out, "X_BT", model.X_BT().R, model.X_BT().p);
  const Vector3d& g = model.gravity_W();
  out << "gravity_W " << exact(g[0]) << ' ' << exact(g[1]) << ' ' << exact(g[2]) << '\n';
  for (const Link& l : model.links()) {
    out << "link " << l.joint_name << '\n';
    put(out, "X_PB", l.X_PB.R, l.X_PB.p);
    out << "axis_B " << exact(l.axis_B[0]) << ' ' << exact(l.axis_B[1]) << ' ' << exact(l.axis_B[2]) << '\n';
    out << "anchor_B " << exact(l.anchor_B[0]) << ' ' << exact(l.anchor_B[1]) << ' ' << exact(l.anchor_B[2]) << '\n';
    out << "q_ref " << exact(l.q_ref) << '\n' << "mass " << exact(l.mass) << '\n';
    out << "com_B " << exact(l.com_B[0]) << ' ' << exact(l.com_B[1]) << ' ' << exact(l.com_B[2]) << '\n';
    out << "I_com_B";
    for (int k = 0; k < 9; ++k) out << ' ' << exact(l.I_com_B(k / 3, k % 3));
    out << '\n';
    out << "armature " << exact(l.armature) << '\n' << "damping " << exact(l.damping) << '\n';
    out << "friction_loss " << exact(l.friction_loss) << '\n';
    out << "q_min " << exact(l.q_min) << '\n' << "q_max " << exact(l.q_max) << '\n';
    out << "tau_max " << exact(l.tau_max) << '\n';
  }
}

ArmModel read_arm_model(std::istream& in) {
  Reader r(in);
  if (r.integer(kArmFileMagic) != kArmFileVersion) r.fail("unsupported format version (this library reads version 1)");
  const int dof = r.integer("dof");
  if (dof < 1 || dof > kMaxDof) r.fail("dof must be in [1, " + std::to_string(kMaxDof) + "]");
  const int tool_link = r.integer("tool_link");
  const Pose X_BT = r.pose("X_BT");
  const Vector3d gravity_W = r.vec3("gravity_W");
  std::vector<Link> links(static_cast<size_t>(dof));
  for (Link& l : links) {
    l.joint_name = r.line("link", 1)[0];
    l.X_PB = r.pose("X_PB");
    l.axis_B = r.vec3("axis_B");
    l.anchor_B = r.vec3("anchor_B");
    l.q_ref = r.scalar("q_ref");
    l.mass = r.scalar("mass");
    l.com_B = r.vec3("com_B");
    l.I_com_B = r.mat3("I_com_B");
    l.armature = r.scalar("armature");
    l.damping = r.scalar("damping");
    l.friction_loss = r.scalar("friction_loss");
    l.q_min = r.scalar("q_min");
    l.q_max = r.scalar("q_max");
    l.tau_max = r.scalar("tau_max");
  }
  return ArmModel(std::move(links), tool_link, X_BT, gravity_W);
}

void save_arm_model(const std::string& path, const ArmModel& model) {
  std::ostringstream text;
  write_arm_model(text, model);
  std::ofstream out(path);
  if (!out) throw std::invalid_argument("cannot write the arm model to '" + path + "'");
  out << text.str();
  if (!out) throw std::invalid_argument("cannot write the arm model to '" + path + "'");
}

ArmModel load_arm_model(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("cannot read the arm model '" + path + "'");
  try {
    return read_arm_model(in);
  } catch (const std::invalid_argument& error) {
    throw std::invalid_argument(path + ": " + error.what());
  }
}

}  // namespace telesar
