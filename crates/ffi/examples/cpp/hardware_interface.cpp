// The impadm controller behind a ros2_control-style hardware interface, without ROS.
//
// `impadm::Controller` is an RAII wrapper around the C handle (freed in its destructor, errors
// thrown as `impadm::Error` with the library's message). `MassHardwareInterface` has the shape of
// a ros2_control SystemInterface plus its controller: the constructor (on_init) builds the controller from a
// scenario file (its first run, or the one named), read() copies the drive's state interfaces (position, velocity, force), update()
// runs the controller, write() hands the command interface (effort, or a set-point with its rate)
// to the drive. The drive is a simulated 1-DOF mass against a spring, as in mass_loop.c; in its
// admittance phase it runs the library's servo law.
//
// Build (from the repository root, after `cargo build --release -p impadm-ffi`):
//   c++ -std=c++17 -O2 -Icrates/ffi/include crates/ffi/examples/cpp/hardware_interface.cpp
//       -Ltarget/release -limpadm_ffi -Wl,-rpath,$PWD/target/release -o hardware_interface
// Run: ./hardware_interface SCENARIO.toml [samples [run]]   (prints every sample, then the end)
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "impadm.h"

namespace impadm {

class Error : public std::runtime_error {
 public:
  Error(const char* call, impadm_status status)
      : std::runtime_error(std::string(call) + ": " + impadm_status_name(status) + ": " +
                           last_message()),
        status_(status) {}
  impadm_status status() const { return status_; }

 private:
  static std::string last_message() {
    std::string msg(impadm_last_error_message(nullptr, 0) + 1, '\0');
    impadm_last_error_message(msg.data(), msg.size());
    msg.pop_back();  // the NUL
    return msg;
  }
  impadm_status status_;
};

inline void check(const char* call, impadm_status s) {
  if (s != IMPADM_OK) throw Error(call, s);
}

// Owns one controller handle: movable, not copyable; freed once.
class Controller {
 public:
  static Controller from_scenario(const std::string& toml, const char* run = nullptr) {
    impadm_controller* h = nullptr;
    check("impadm_controller_new_from_scenario",
          impadm_controller_new_from_scenario(toml.c_str(), run, &h));
    return Controller(h);
  }
  // Files the scenario names (map, weights) are relative to its folder.
  static Controller from_scenario_file(const std::string& path, const char* run = nullptr) {
    impadm_controller* h = nullptr;
    check("impadm_controller_new_from_scenario_file",
          impadm_controller_new_from_scenario_file(path.c_str(), run, &h));
    return Controller(h);
  }

  // Real-time safe: no allocation unless it fails (and then it throws, which allocates).
  impadm_mass_command update(double t, double x, double v, double force,
                             const impadm_ref1* reference = nullptr) {
    impadm_mass_command c;
    check("impadm_mass_update", impadm_mass_update(h_.get(), t, x, v, force, reference, &c));
    return c;
  }
  double servo_force(double t, double t_k, double x, double v, const impadm_mass_command& c) {
    double f = 0.0;
    check("impadm_mass_servo_force",
          impadm_mass_servo_force(h_.get(), t, t_k, x, v, c.setpoint, c.setpoint_rate, &f));
    return f;
  }
  double sample_period() const {
    double T = 0.0;
    check("impadm_controller_sample_period", impadm_controller_sample_period(h_.get(), &T));
    return T;
  }
  double duty() const {
    double n = 0.0;
    check("impadm_controller_duty", impadm_controller_duty(h_.get(), &n));
    return n;
  }
  void reset() { check("impadm_controller_reset", impadm_controller_reset(h_.get())); }

 private:
  struct Free {
    void operator()(impadm_controller* h) const { impadm_controller_free(h); }
  };
  explicit Controller(impadm_controller* h) : h_(h) {}
  std::unique_ptr<impadm_controller, Free> h_;
};

}  // namespace impadm

// The drive: a 1-DOF mass against a spring, RK4 at T / 10.
struct SimulatedDrive {
  double x = 0.0, v = 0.0, t = 0.0;
  double stiffness = 1300.0, mass = 1.0, viscous = 1.0, coulomb = 3.0;

  template <class Force>
  void step(double T, Force drive_force) {
    const int substeps = 10;
    const double dt = T / substeps, t_k = t;
    auto acc = [&](double tt, double xx, double vv) {
      const double sgn = (vv > 0.0) - (vv < 0.0);
      return (drive_force(tt, t_k, xx, vv) - stiffness * xx - viscous * vv - coulomb * sgn) / mass;
    };
    for (int s = 0; s < substeps; ++s) {
      const double ts = t_k + s * dt, x0 = x, v0 = v;
      const double k1x = v0, k1v = acc(ts, x0, v0);
      const double k2x = v0 + dt / 2 * k1v, k2v = acc(ts + dt / 2, x0 + dt / 2 * k1x, k2x);
      const double k3x = v0 + dt / 2 * k2v, k3v = acc(ts + dt / 2, x0 + dt / 2 * k2x, k3x);
      const double k4x = v0 + dt * k3v, k4v = acc(ts + dt, x0 + dt * k3x, k4x);
      x = x0 + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
      v = v0 + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    }
    t += T;
  }
};

enum class return_type { OK, ERROR };

class MassHardwareInterface {
 public:
  // on_init: the controller of run `run` (nullptr: the first) of a scenario file.
  MassHardwareInterface(const std::string& scenario_file, const char* run)
      : controller_(impadm::Controller::from_scenario_file(scenario_file, run)),
        period_(controller_.sample_period()) {}

  // State interfaces <- drive.
  return_type read(double /*time*/) {
    position_ = drive_.x;
    velocity_ = drive_.v;
    force_ = -drive_.stiffness * drive_.x;  // an ideal force/torque sensor
    return return_type::OK;
  }

  // The controller: state interfaces -> command interface.
  return_type update(double time) {
    try {
      command_ = controller_.update(time, position_, velocity_, force_);
      command_time_ = time;
      return return_type::OK;
    } catch (const impadm::Error& e) {
      std::fprintf(stderr, "update: %s\n", e.what());
      return return_type::ERROR;
    }
  }

  // Command interface -> drive, held over one period.
  return_type write(double /*time*/) {
    const impadm_mass_command c = command_;
    drive_.step(period_, [&](double t, double t_k, double x, double v) {
      // A set-point has weight 1 and effort 0; averaged control blends the two.
      return c.kind == IMPADM_COMMAND_EFFORT
                 ? c.effort
                 : (1.0 - c.weight) * c.effort + c.weight * controller_.servo_force(t, t_k, x, v, c);
    });
    return return_type::OK;
  }

  double period() const { return period_; }
  double position() const { return position_; }
  double velocity() const { return velocity_; }
  double force() const { return force_; }
  const impadm_mass_command& command() const { return command_; }
  double duty() const { return controller_.duty(); }
  double drive_position() const { return drive_.x; }

 private:
  impadm::Controller controller_;
  double period_;
  SimulatedDrive drive_;
  double position_ = 0.0, velocity_ = 0.0, force_ = 0.0, command_time_ = 0.0;
  impadm_mass_command command_{};
};

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s SCENARIO.toml [samples [run]]\n", argv[0]);
    return 2;
  }
  const long samples = argc > 2 ? std::stol(argv[2]) : 2000;
  const char* run = argc > 3 ? argv[3] : nullptr;
  try {
    MassHardwareInterface hw(argv[1], run);
    for (long k = 0; k < samples; ++k) {
      const double t = static_cast<double>(k) * hw.period();
      if (hw.read(t) != return_type::OK || hw.update(t) != return_type::OK ||
          hw.write(t) != return_type::OK)
        return 1;
      const impadm_mass_command& c = hw.command();
      std::printf("sample %ld %.17g %.17g %.17g %.17g %d %.17g %.17g %.17g\n", k, t,
                  hw.position(), hw.velocity(), hw.force(), static_cast<int>(c.kind), c.effort,
                  c.setpoint, c.setpoint_rate);
    }
    std::printf("final x = %.17g m; duty %.2f\n", hw.drive_position(), hw.duty());
    // A wrong call is an exception with the library's message, and the handle is still freed.
    try {
      impadm::Controller::from_scenario("plant = \"mass\"\n[controller]\nkind = \"hybird\"\n");
    } catch (const impadm::Error& e) {
      std::printf("a bad scenario: %s\n", e.what());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
