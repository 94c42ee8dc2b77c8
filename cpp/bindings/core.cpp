// telesar._core: the C++ rigid-body core bound to Python.
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "arm.hpp"
#include "convert.hpp"
#include "telesar/crba.hpp"
#include "telesar/jacobian.hpp"
#include "telesar/kinematics.hpp"
#include "telesar/model_io.hpp"
#include "telesar/rnea.hpp"
#include "telesar/so3.hpp"

namespace py = pybind11;
namespace cv = telesar::py_convert;
using telesar::ArmData;
using telesar::ArmModel;
using telesar::Link;
using telesar::VectorXq;
using telesar::py_convert::Arm;

namespace {

// A Link field whose assignment checks the value (from_py: shape -> ValueError "name must have
// shape (3,), got ...", type -> TypeError); the model validates the values when it is built.
template <typename T, typename ToPy, typename FromPy>
void field(py::class_<Link>& c, const char* name, T Link::* f, ToPy to_py, FromPy from_py, const char* doc) {
  c.def_property(
      name, [f, to_py](const Link& l) { return to_py(l.*f); },
      [f, name, from_py](Link& l, const py::handle& v) { l.*f = from_py(v, name); }, doc);
}

void bind_link(py::module_& m) {
  py::class_<Link> link(m, "Link", "One link of a serial arm and the hinge joint that moves it (SI units).");
  // The converters of the checked fields: (3,) vectors, (3, 3) matrices, numbers.
  const auto vec = [](const telesar::Vector3d& x) { return cv::to_numpy(x); };
  const auto to_vec = [](const py::handle& v, const char* n) { return cv::vector<telesar::Vector3d>(v, 3, n, true); };
  const auto mat = [](const telesar::Matrix3d& x) { return cv::to_numpy_2d(x); };
  const auto to_mat = [](const py::handle& v, const char* n) { return cv::matrix<telesar::Matrix3d>(v, 3, 3, n); };
  const auto num = [](double x) { return x; };
  const auto to_num = [](const py::handle& v, const char* n) { return cv::scalar(v, n); };
  field(link, "axis_B", &Link::axis_B, vec, to_vec, "(3,) joint axis in the body frame");
  field(link, "anchor_B", &Link::anchor_B, vec, to_vec, "(3,) [m] joint position in the body frame");
  field(link, "q_ref", &Link::q_ref, num, to_num, "[rad] joint angle at which the body is at X_PB");
  field(link, "mass", &Link::mass, num, to_num, "[kg]");
  field(link, "com_B", &Link::com_B, vec, to_vec, "(3,) [m] centre of mass in the body frame");
  field(link, "I_com_B", &Link::I_com_B, mat, to_mat, "(3, 3) [kg m^2] inertia about the com, body axes");
  field(link, "armature", &Link::armature, num, to_num, "[kg m^2] reflected rotor inertia");
  field(link, "damping", &Link::damping, num, to_num, "[N m s/rad] viscous friction");
  field(link, "friction_loss", &Link::friction_loss, num, to_num, "[N m] Coulomb friction");
  field(link, "q_min", &Link::q_min, num, to_num, "[rad]");
  field(link, "q_max", &Link::q_max, num, to_num, "[rad]");
  field(link, "tau_max", &Link::tau_max, num, to_num, "[N m] torque bound |tau| <= tau_max");
  link.def(py::init<>())
      .def_readwrite("joint_name", &Link::joint_name)
      .def_property(
          "X_PB", [](const Link& l) { return cv::homogeneous(l.X_PB); },
          [](Link& l, const py::handle& T) { l.X_PB = cv::pose(T, "X_PB"); },
          "(4, 4) pose of the body frame in its parent's frame at q = q_ref")
      .def(py::pickle(
          [](const Link& l) {
            return py::make_tuple(l.joint_name, cv::homogeneous(l.X_PB), l.axis_B, l.anchor_B, l.q_ref, l.mass, l.com_B,
                                  l.I_com_B, l.armature, l.damping, l.friction_loss, l.q_min, l.q_max, l.tau_max);
          },
          [](const py::tuple& t) {
            if (t.size() != 14) throw py::value_error("bad Link state");
            Link l;
            l.joint_name = t[0].cast<std::string>();
            l.X_PB = cv::pose(t[1], "X_PB");
            l.axis_B = t[2].cast<telesar::Vector3d>();
            l.anchor_B = t[3].cast<telesar::Vector3d>();
            l.q_ref = t[4].cast<double>();
            l.mass = t[5].cast<double>();
            l.com_B = t[6].cast<telesar::Vector3d>();
            l.I_com_B = t[7].cast<telesar::Matrix3d>();
            l.armature = t[8].cast<double>();
            l.damping = t[9].cast<double>();
            l.friction_loss = t[10].cast<double>();
            l.q_min = t[11].cast<double>();
            l.q_max = t[12].cast<double>();
            l.tau_max = t[13].cast<double>();
            return l;
          }));
}

void bind_arm(py::module_& m) {
  py::class_<Arm>(m, "ArmModel",
                  "A serial arm of hinge joints: the C++ ArmModel (its constants) together with its own\n"
                  "ArmData (the workspace its methods write).")
      .def(py::init([](std::vector<Link> links, const py::handle& tool_link, const py::handle& X_BT,
                       const py::handle& gravity) {
             return std::make_unique<Arm>(std::move(links), cv::integer<int>(tool_link, "tool_link"), X_BT, gravity);
           }),
           py::arg("links"), py::arg("tool_link"), py::arg("X_BT"), py::arg("gravity"))
      .def(py::pickle(
          [](const Arm& a) {
            return py::make_tuple(a.model.links(), a.model.tool_link(), cv::homogeneous(a.model.X_BT()),
                                  cv::to_numpy(a.model.gravity_W()));
          },
          [](const py::tuple& t) {
            if (t.size() != 4) throw py::value_error("bad ArmModel state");
            return Arm(t[0].cast<std::vector<Link>>(), t[1].cast<int>(), t[2], t[3]);
          }))
      .def(
          "save", [](const Arm& a, const std::string& path) { telesar::save_arm_model(path, a.model); },
          py::arg("path"), "Writes the model as a text file that C++ programs load (telesar/model_io.hpp).")
      .def_property_readonly("dof", [](const Arm& a) { return a.model.dof(); })
      .def_property_readonly("links", [](const Arm& a) { return a.model.links(); })
      .def_property_readonly("tool_link", [](const Arm& a) { return a.model.tool_link(); })
      .def_property_readonly("X_BT", [](const Arm& a) { return cv::homogeneous(a.model.X_BT()); })
      .def_property_readonly("gravity", [](const Arm& a) { return cv::to_numpy(a.model.gravity_W()); })
      .def_property_readonly("joint_names",
                             [](const Arm& a) {
                               std::vector<std::string> names;
                               for (const Link& l : a.model.links()) names.push_back(l.joint_name);
                               return names;
                             })
      .def_property_readonly("lower_limits",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.q_min; }); })
      .def_property_readonly("upper_limits",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.q_max; }); })
      .def_property_readonly("torque_limits",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.tau_max; }); })
      .def_property_readonly("armature",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.armature; }); })
      .def_property_readonly("damping",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.damping; }); })
      .def_property_readonly("friction_loss",
                             [](const Arm& a) { return a.per_joint([](const Link& l) { return l.friction_loss; }); })
      .def(
          "tool_pose",
          [](Arm& a, const py::handle& q) {
            telesar::forward_kinematics(a.model, a.data, a.q(q));
            return cv::to_numpy_2d(cv::homogeneous(a.data.X_WT));
          },
          py::arg("q"), "X_WT (4, 4): homogeneous pose of the tool in the world for q (dof,) [rad].")
      .def(
          "link_poses",
          [](Arm& a, const py::handle& q) {
            telesar::forward_kinematics(a.model, a.data, a.q(q));
            const int n = a.model.dof();
            py::array_t<double> out({n, 4, 4});
            for (int i = 0; i < n; ++i) {
              const Eigen::Matrix4d T = cv::homogeneous(a.data.X_WB[i]);
              for (int r = 0; r < 4; ++r)
                for (int c = 0; c < 4; ++c) out.mutable_at(i, r, c) = T(r, c);
            }
            return out;
          },
          py::arg("q"), "X_WB (dof, 4, 4): pose of every link's body frame in the world for q (dof,) [rad].")
      .def(
          "jacobian",
          [](Arm& a, const py::handle& q) {
            telesar::forward_kinematics(a.model, a.data, a.q(q));
            telesar::tool_jacobian(a.model, a.data);
            return cv::to_numpy_2d(a.data.J_WT);
          },
          py::arg("q"), "J_WT (6, dof): maps qd to [tool-point velocity [m/s]; angular velocity [rad/s]] in W.")
      .def(
          "tool_twist",
          [](Arm& a, const py::handle& q, const py::handle& qd) {
            const VectorXq qdv = a.q(qd, "qd");
            telesar::forward_kinematics(a.model, a.data, a.q(q));
            telesar::tool_jacobian(a.model, a.data);
            return cv::to_numpy(telesar::Vector6d(a.data.J_WT * qdv));
          },
          py::arg("q"), py::arg("qd"),
          "V_WT = J_WT qd (6,) [m/s; rad/s]: the tool's twist in W (the C++ loops' product).")
      .def(
          "jacobian_dot_qdot",
          [](Arm& a, const py::handle& q, const py::handle& qd) {
            const VectorXq qv = a.q(q), qdv = a.q(qd, "qd");
            telesar::forward_kinematics(a.model, a.data, qv);
            telesar::tool_jacobian(a.model, a.data);
            telesar::tool_jacobian_dot_qdot(a.model, a.data, qdv);
            if (!a.data.Jdot_qd_WT.allFinite())
              throw py::value_error(
                  "jacobian_dot_qdot: the result overflowed (not finite) although every input "
                  "is finite; qd too large");
            return cv::to_numpy(a.data.Jdot_qd_WT);
          },
          py::arg("q"), py::arg("qd"),
          "(dJ_WT/dt) qd (6,) [m/s^2; rad/s^2]: tool acceleration = J qdd + Jdot qd (classical).")
      .def(
          "inverse_dynamics",
          [](Arm& a, const py::handle& q, const py::handle& qd, const py::handle& qdd, const py::handle& F_ext_WT) {
            const VectorXq qv = a.q(q), qdv = a.q(qd, "qd"), qddv = a.q(qdd, "qdd");
            const telesar::Vector6d F =
                F_ext_WT.is_none() ? telesar::Vector6d::Zero() : cv::vector<telesar::Vector6d>(F_ext_WT, 6, "F_ext_WT");
            telesar::rnea(a.model, a.data, qv, qdv, qddv, F);
            if (a.data.tau.allFinite()) return cv::to_numpy(a.data.tau);
            // Finite inputs, a non-finite tau: which input overflowed (each alone; q enters bounded).
            const VectorXq zero = VectorXq::Zero(a.model.dof());
            const telesar::Vector6d none = telesar::Vector6d::Zero();
            std::string culprits;
            auto alone = [&](const char* name, const VectorXq& qd_, const VectorXq& qdd_, const telesar::Vector6d& F_) {
              telesar::rnea(a.model, a.data, qv, qd_, qdd_, F_);
              if (!a.data.tau.allFinite()) culprits += (culprits.empty() ? "" : " and ") + std::string(name);
            };
            alone("qd", qdv, zero, none);
            alone("qdd", zero, qddv, none);
            alone("F_ext_WT", zero, zero, F);
            throw py::value_error(
                "inverse_dynamics: the result overflowed (not finite) although every input is "
                "finite; " +
                (culprits.empty() ? "qd, qdd and F_ext_WT together" : culprits) + " too large");
          },
          py::arg("q"), py::arg("qd"), py::arg("qdd"), py::arg("F_ext_WT") = py::none(),
          "tau (dof,) [N m] = M(q) qdd + V(q, qd) + G(q) + armature qdd - J_WT^T F_ext_WT (eq. 1);\nF_ext_WT (6,): "
          "[force "
          "[N]; torque [N m] about the tool origin] in W, on the tool.")
      .def(
          "gravity_torques",
          [](Arm& a, const py::handle& q) {
            telesar::gravity_torques(a.model, a.data, a.q(q));
            return cv::to_numpy(a.data.tau);
          },
          py::arg("q"), "G(q) (dof,) [N m]: torques that hold the arm still against gravity.")
      .def(
          "mass_matrix",
          [](Arm& a, const py::handle& q) {
            telesar::crba(a.model, a.data, a.q(q));
            return cv::to_numpy_2d(a.data.M);
          },
          py::arg("q"), "M(q) + diag(armature) (dof, dof) [kg m^2], as MuJoCo's mj_fullM.");
}

// An instance made by __new__ alone (no __init__) holds no C++ object; pybind11 then allocates
// one, unconstructed, the first time a method reads it. Each class's allocator below raises
// TypeError instead, naming the class (one allocator per class: pybind11 hands it only a size).
constexpr std::size_t kMaxClasses = 64;
std::array<const char*, kMaxClasses> class_names{};

py::type_error uninitialised(const char* class_name) {
  return py::type_error(std::string(class_name) + ".__init__ was not called (the object was made by __new__ " +
                        "alone): it holds no C++ object to use");
}

template <std::size_t I>
void* refuse_uninitialised(std::size_t) {
  throw uninitialised(class_names[I]);
}

template <std::size_t... I>
constexpr std::array<void* (*)(std::size_t), sizeof...(I)> refusers(std::index_sequence<I...>) {
  return {&refuse_uninitialised<I>...};
}

// pickle's protocols 0 and 1 (copyreg._reduce_ex) call pybind11_object(self), which aborts the
// interpreter: every class reduces as protocol 2 does, from its __getstate__ if it has
// __setstate__ (py::pickle), else TypeError "cannot pickle", as Python's own objects say.
py::object reduce_ex(const py::handle& self, const py::handle& /*protocol*/) {
  for (auto vh : py::detail::values_and_holders(reinterpret_cast<py::detail::instance*>(self.ptr())))
    if (!vh.holder_constructed()) throw uninitialised(vh.type->type->tp_name);
  const py::object cls = py::type::of(self);
  const py::object object = py::module_::import("builtins").attr("object");
  if (!cls.attr("__reduce__").is(object.attr("__reduce__"))) return self.attr("__reduce__")();
  if (!py::hasattr(cls, "__setstate__"))
    throw py::type_error("cannot pickle '" + py::str(cls.attr("__qualname__")).cast<std::string>() + "' object");
  const py::object newobj = py::module_::import("copyreg").attr("__newobj__");
  return py::make_tuple(newobj, py::make_tuple(cls), self.attr("__getstate__")());
}

void guard_uninitialised(py::module_& m) {
  static constexpr auto allocators = refusers(std::make_index_sequence<kMaxClasses>{});
  std::size_t n = 0;
  for (const auto& [name, value] : m.attr("__dict__").cast<py::dict>()) {
    if (!PyType_Check(value.ptr())) continue;
    auto* type = reinterpret_cast<PyTypeObject*>(value.ptr());
    py::detail::type_info* info = py::detail::get_type_info(type);
    if (!info || info->type != type) continue;  // not a class bound here
    if (n == kMaxClasses) py::pybind11_fail("guard_uninitialised: raise kMaxClasses");
    class_names[n] = type->tp_name;
    info->operator_new = allocators[n++];
    py::setattr(value, "__reduce_ex__",
                py::cpp_function(&reduce_ex, py::name("__reduce_ex__"), py::is_method(value), py::arg("protocol")));
  }
}

}  // namespace

void bind_control(py::module_& m);  // bind_control.cpp
void bind_safety(py::module_& m);   // bind_safety.cpp
void bind_control_tick(py::module_& m);  // bind_tick.cpp
void bind_protocol(py::module_& m);  // bind_protocol.cpp
void bind_host(py::module_& m);     // bind_host.cpp
void bind_sim(py::module_& m);      // bind_sim.cpp
void bind_live(py::module_& m);     // bind_live.cpp
void bind_master(py::module_& m);   // bind_master.cpp
void bind_link_packets(py::module_& m);  // bind_link.cpp
void bind_teleop(py::module_& m);   // bind_teleop.cpp
void bind_bilateral(py::module_& m);  // bind_bilateral.cpp

PYBIND11_MODULE(_core, m) {
  m.doc() = "telesar's C++ rigid-body core (no Python or MuJoCo inside).";
  m.attr("MAX_DOF") = telesar::kMaxDof;
  // std::invalid_argument from the core reaches Python as ValueError.
  m.def(
      "rotation_vector",
      [](const py::handle& R) {
        const telesar::Matrix3d M = cv::matrix<telesar::Matrix3d>(R, 3, 3, "R");
        if (!telesar::is_rotation(M)) throw py::value_error("R must be a rotation matrix");
        return cv::to_numpy(telesar::rotation_vector(M));
      },
      py::arg("R"), "Rotation vector (3,) [rad] (axis * angle, angle in [0, pi]) of R (3, 3): log of SO(3).");
  m.def(
      "real_array",
      [](const py::handle& value, const std::string& name, const std::optional<std::vector<cv::Integer<py::ssize_t>>>& shape,
         bool finite) {
        const cv::Array a = cv::as_array(value, name.c_str());
        if (shape) {
          const std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
          const std::vector<py::ssize_t> expected(shape->begin(), shape->end());
          if (got != expected) {
            cv::Array want(expected);
            throw py::value_error(name + " must have shape " + cv::shape_str(want) + ", got " + cv::shape_str(a));
          }
        }
        if (finite) cv::check_finite(a, name.c_str());
        return py::array_t<double>(a.request());  // a copy: the caller's data stays its own
      },
      py::arg("value"), py::arg("name"), py::arg("shape") = py::none(), py::arg("finite") = true,
      "value as a float64 array, checked as every argument of the core is: TypeError for a dtype that is not a\n"
      "real number (complex, str, datetime, structured, object), ValueError for None, masked entries, another\n"
      "shape than shape (a tuple; None: any) or, with finite, a non-finite entry; each message names name.");
  bind_link(m);
  bind_arm(m);
  m.def(
      "read_arm_file",
      [](const std::string& path) {
        const telesar::ArmModel a = telesar::load_arm_model(path);
        return py::make_tuple(a.links(), a.tool_link(), cv::homogeneous(a.X_BT()), cv::to_numpy(a.gravity_W()));
      },
      py::arg("path"), "(links, tool_link, X_BT, gravity) of an arm file written by ArmModel.save.");
  bind_control(m);
  bind_safety(m);
  bind_control_tick(m);
  bind_protocol(m);
  bind_host(m);
  bind_sim(m);
  bind_live(m);
  bind_master(m);
  bind_link_packets(m);
  bind_teleop(m);
  bind_bilateral(m);
  guard_uninitialised(m);
}
