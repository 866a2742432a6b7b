#pragma once
// The simulated machine's parameters that a scenario sets under `plant:` and hil-plant takes on
// its command line. This table is their one definition (name, option, range, help): the
// scenario reader, the plant's options and the launcher's argument list all walk it.

#include <array>
#include <cmath>
#include <string>
#include <string_view>

namespace hil::plant {

struct MachineOptions {
  double mass_scale = 1.0;            // true masses = nominal × this
  double inertia_scale = 1.0;         // true inertias = nominal × this
  double geometry_offset_m = 0.0;     // standard deviation of the attachment-point offsets
  double encoder_noise_counts = 0.0;  // standard deviation, in encoder counts
  bool friction = true;
  int watchdog_periods = 0;  // 0: the default for the timing (default_watchdog_periods)
  // The standby's answer replaces the owner's missing one from this many consecutive missing
  // answers on (command_arbiter.hpp); 0: never, the owner's last command is held until its lease.
  int failover_after_missing = 2;
  // Gearheads of the geared actuators (SPIDER4's four chains): 0 stiffness = rigid, the papers'
  // model. Values of the WITTENSTEIN TP+ family in plant/README.md, "Gearheads".
  double gearhead_stiffness_nm_per_arcmin = 0.0;
  double gearhead_backlash_arcmin = 0.0;
  double gearhead_damping_ratio = 0.05;
  // RK4 sub-steps per control period; 0: as many as the fastest drive mode needs for accuracy
  // (PlantSimulator::substeps, plant/README.md "Integration"). Fewer: a faster, coarser plant.
  int integrator_substeps = 0;
};

enum class MachineRange {
  positive,      // a number > 0
  non_negative,  // a number >= 0
  count,         // an integer in [min, max]
  switch_,       // true or false; the option turns it off
};

struct MachineParameter {
  std::string_view key;   // under `plant:` in a scenario
  std::string_view flag;  // hil-plant's option
  std::string_view help;
  std::string_view unit;  // of a number, for messages
  MachineRange range;
  long long min = 0;  // count
  long long max = 0;
  double MachineOptions::*real = nullptr;
  int MachineOptions::*count = nullptr;
  bool MachineOptions::*on = nullptr;
};

inline constexpr std::array<MachineParameter, 11> kMachineParameters{{
    {"mass_scale", "--mass-scale", "true masses = nominal × this", "", MachineRange::positive, 0, 0,
     &MachineOptions::mass_scale},
    {"inertia_scale", "--inertia-scale", "true inertias = nominal × this", "", MachineRange::positive, 0, 0,
     &MachineOptions::inertia_scale},
    {"geometry_offset_m", "--geometry-offset", "m, standard deviation of the attachment-point offsets", "m",
     MachineRange::non_negative, 0, 0, &MachineOptions::geometry_offset_m},
    {"encoder_noise_counts", "--encoder-noise", "encoder noise, standard deviation in counts", "counts",
     MachineRange::non_negative, 0, 0, &MachineOptions::encoder_noise_counts},
    {"friction", "--no-friction", "no actuator friction (the papers' idealisation)", "", MachineRange::switch_, 0, 0,
     nullptr, nullptr, &MachineOptions::friction},
    {"watchdog_periods", "--watchdog-periods",
     "safe stop after this many periods without a command (0: 5 in lockstep, 25 ms of periods in realtime)", "",
     MachineRange::count, 0, 1'000'000, nullptr, &MachineOptions::watchdog_periods},
    {"failover_after_missing", "--failover-after",
     "apply a hot standby's answer once the owner has sent nothing for this many periods (0: never; hold the "
     "owner's last command until its liveliness lease runs out)",
     "", MachineRange::count, 0, 1'000'000, nullptr, &MachineOptions::failover_after_missing},
    {"gearhead_stiffness_nm_per_arcmin", "--gear-stiffness",
     "N·m/arcmin, torsional rigidity of the geared actuators' gearheads (0: rigid, the papers' model)", "N·m/arcmin",
     MachineRange::non_negative, 0, 0, &MachineOptions::gearhead_stiffness_nm_per_arcmin},
    {"gearhead_backlash_arcmin", "--gear-backlash", "arcmin, total torsional backlash of those gearheads (needs a stiffness)",
     "arcmin", MachineRange::non_negative, 0, 0, &MachineOptions::gearhead_backlash_arcmin},
    {"gearhead_damping_ratio", "--gear-damping", "damping ratio of the gearhead spring against the motor's rotor", "",
     MachineRange::non_negative, 0, 0, &MachineOptions::gearhead_damping_ratio},
    {"integrator_substeps", "--substeps",
     "RK4 sub-steps per period (0: automatic, what the fastest drive mode needs; fewer is faster and coarser)", "",
     MachineRange::count, 0, 10'000, nullptr, &MachineOptions::integrator_substeps},
}};

// Why `value` is outside the parameter's range, as a reader says it ("expected a number > 0,
// got -1"); empty when it is inside.
inline std::string out_of_range(const MachineParameter& p, double value) {
  const auto shown = [](double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  switch (p.range) {
    case MachineRange::positive:
      return std::isfinite(value) && value > 0.0 ? "" : "expected a number > 0, got " + shown(value);
    case MachineRange::non_negative:
      return std::isfinite(value) && value >= 0.0 ? "" : "expected a number >= 0, got " + shown(value);
    case MachineRange::count:
      return value == std::floor(value) && value >= static_cast<double>(p.min) && value <= static_cast<double>(p.max)
                 ? ""
                 : "expected an integer from " + std::to_string(p.min) + " to " + std::to_string(p.max) + ", got " +
                       shown(value);
    case MachineRange::switch_:
      return "";
  }
  return "";
}

}  // namespace hil::plant
