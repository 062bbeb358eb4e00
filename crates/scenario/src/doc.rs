//! The scenario schema: what a run's TOML document may hold.
//!
//! Every field is optional in the file; [`crate::load_str`] fills the defaults (which depend on the
//! plant) and writes them back, so a resolved document names every value a run used.

use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// Which plant a run simulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantKind {
    /// The 1-DOF mass of thesis ch. 2.
    #[default]
    Mass,
    /// The 2-link arm of thesis ch. 3.
    Arm,
}

/// One run's document (the base merged with the run's overrides).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RunDoc {
    /// Title of the scenario (figures, reports).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Free text describing the scenario.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The run's label (defaults to the controller's label).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// `"mass"` or `"arm"`.
    #[serde(default)]
    pub plant: PlantKind,
    /// Simulated time `T_sim` (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Seed of the force-noise generator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Normal displacement beyond which a run counts as diverged (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_bound: Option<f64>,
    /// Clocks.
    #[serde(default)]
    pub timing: TimingDoc,
    /// The 1-DOF plant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<MassDoc>,
    /// The 2-link arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm: Option<ArmDoc>,
    /// The arm controllers' model, as scale factors of the true arm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<ArmModelDoc>,
    /// The desired impedance along the controlled direction.
    #[serde(default)]
    pub target: TargetDoc,
    /// The drive's inner position servo.
    #[serde(default)]
    pub servo: ServoDoc,
    /// The controller.
    #[serde(default)]
    pub controller: ControllerDoc,
    /// The environment.
    #[serde(default)]
    pub environment: EnvironmentDoc,
    /// The commanded virtual position.
    #[serde(default)]
    pub command: CommandDoc,
    /// The force sensor.
    #[serde(default)]
    pub sensor: SensorDoc,
    /// The safety layer's guards (MODEL §17); absent: all off.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety: Option<SafetyDoc>,
}

/// `[safety]`: the guards around the controller (MODEL §17). Each absent key turns its guard
/// off; `retarget_time` defaults to 0.1 s.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SafetyDoc {
    /// Each effort component clamped to ± this (N; N·m per joint for the arm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub effort_limit: Option<f64>,
    /// A set-point's speed bound per component (m/s; rad/s per joint for the arm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub setpoint_velocity_limit: Option<f64>,
    /// A set-point's acceleration bound per component (m/s²; rad/s²).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub setpoint_acceleration_limit: Option<f64>,
    /// The largest change of the duty from one switching period to the next, in (0, 1].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duty_step_limit: Option<f64>,
    /// A force measurement older than this (s) is a fault.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stale_after: Option<f64>,
    /// A fault clears by itself after this long (s) of good measurements; absent: latched.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub recover_after: Option<f64>,
    /// Cutoff (Hz) of a first-order low-pass filter on the measured force.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub force_filter: Option<f64>,
    /// The time (s) over which a change of the desired impedance ramps (default 0.1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub retarget_time: Option<f64>,
}

/// `[timing]`: the two clocks of the digital loop.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimingDoc {
    /// `T`, the controller's sample period (s). Default 0.001.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_period: Option<f64>,
    /// Plant/servo RK4 steps per sample. Default 10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub substeps: Option<u32>,
}

/// `[mass]`: the 1-DOF plant's true parameters and the controllers' model mass.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MassDoc {
    /// `m` (kg). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
    /// `m̂`, the mass the controllers use (kg). Default 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_mass: Option<f64>,
    /// `c_v`, viscous friction (N s/m). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous: Option<f64>,
    /// `F_c`, Coulomb friction (N). Default 3.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<f64>,
}

/// `[arm]`: the 2-link arm's true parameters (thesis §3.3).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArmDoc {
    /// `M_1`, point mass at the elbow (kg). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_mass_1: Option<f64>,
    /// `M_2`, point mass at the end effector (kg). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_mass_2: Option<f64>,
    /// `m_1`, link 1 mass (kg). Default 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_mass_1: Option<f64>,
    /// `m_2`, link 2 mass (kg). Default 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_mass_2: Option<f64>,
    /// `l_1` (m). Default 0.7.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_length_1: Option<f64>,
    /// `l_2` (m). Default 0.5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_length_2: Option<f64>,
    /// `J_1`, motor inertia of joint 1 (kg m²). Default 0.001.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_inertia_1: Option<f64>,
    /// `J_2`, motor inertia of joint 2 (kg m²). Default 0.001.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_inertia_2: Option<f64>,
    /// `g`, along −y (m/s²). Default 9.81.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gravity: Option<f64>,
    /// `c_v`, joint viscous friction (N m s/rad). Default 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub viscous: Option<f64>,
    /// `τ_c`, joint Coulomb friction (N m). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coulomb: Option<f64>,
    /// `q_1(0)` (degrees). Default 90.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_angle_1_deg: Option<f64>,
    /// `q_2(0)` (degrees, elbow branch < 0). Default −120.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_angle_2_deg: Option<f64>,
}

/// `[model]` (arm): the controllers' (and the drive's compensation) parameters as multiples of
/// the true arm's: `M̂ = s_M M`, `m̂ = s_m m`, `Ĵ = s_J J`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ArmModelDoc {
    /// `s_M`. Default 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point_mass_scale: Option<f64>,
    /// `s_m`. Default 0.9.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub link_mass_scale: Option<f64>,
    /// `s_J`. Default 0.8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motor_inertia_scale: Option<f64>,
}

/// `[target]`: the desired impedance `M_d ë + D_d ė + K_d e = F_ext` (eq 2.2).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TargetDoc {
    /// `M_d` (kg). Default 0.8 (mass), 1 (arm).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia: Option<f64>,
    /// `K_d` (N/m). Default 100.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<f64>,
    /// `D_d` (N s/m). Default `2·0.7·sqrt(K_d M_d)`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
}

/// `[servo]`: the drive's PD position loop `F = k_p (x_d − x) − k_v ẋ` (eq 2.6).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ServoDoc {
    /// `k_p` (N/m). Default 1e6.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kp: Option<f64>,
    /// `k_v` (N s/m). Default `2·0.7·sqrt(k_p m)` (mass).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kv: Option<f64>,
}

/// The controller's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKindDoc {
    /// Pure impedance control.
    Impedance,
    /// Pure admittance control.
    Admittance,
    /// The hybrid switch.
    #[default]
    Hybrid,
    /// Averaged control (thesis §2.6.1): both laws at every sample, the drive applying
    /// `(1 − n) F_imp + n F_adm`; the duty is chosen as for the hybrid.
    Averaged,
}

/// The hybrid's duty policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyDoc {
    /// A fixed `n` (`duty`).
    Fixed,
    /// `n(k_e)` looked up in a map file (`map`) for the known environment stiffness.
    Map,
    /// The neural network of a weights file (`weights`).
    Neural,
    /// `n(k̂_e)` looked up in a map file (`map`) at an online stiffness estimate
    /// (`[controller.estimator]`).
    Estimated,
}

impl PolicyDoc {
    /// As a scenario writes it, quoted.
    pub fn quoted(self) -> &'static str {
        match self {
            PolicyDoc::Fixed => "\"fixed\"",
            PolicyDoc::Map => "\"map\"",
            PolicyDoc::Neural => "\"neural\"",
            PolicyDoc::Estimated => "\"estimated\"",
        }
    }
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerDoc {
    /// `"impedance"`, `"admittance"` or `"hybrid"` (default).
    #[serde(default)]
    pub kind: ControllerKindDoc,
    /// The hybrid's policy; inferred from which of `duty`, `map`, `weights` is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy: Option<PolicyDoc>,
    /// The fixed duty cycle `n ∈ [0, 1]` of the hybrid.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duty: Option<f64>,
    /// Map file (CSV with `stiffness` and `duty` columns), relative to the scenario file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub map: Option<String>,
    /// Weights file (JSON), relative to the scenario file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub weights: Option<String>,
    /// `δ`, the switching period (s); a whole multiple of the sample period. Default 0.02.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// What the hybrid does in a period with `n = 1`: `"admittance"` (default: the model
    /// continues, pure admittance) or `"reset"` (the thesis's §2.6.2: the model restarts from the
    /// transfer at every period boundary).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub full_duty: Option<FullDutyDoc>,
    /// The stiffness estimator and how the estimated-map policy uses it
    /// (`policy = "estimated"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimator: Option<EstimatorDoc>,
    /// The oscillation supervisor over the hybrid's policy (given: on).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub supervisor: Option<SupervisorDoc>,
}

/// `[controller.estimator]`: every key optional (MODEL §12a gives the defaults).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorDoc {
    /// Forgetting factor per sample, in (0, 1]. Default 0.99.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forgetting: Option<f64>,
    /// The stiffness assumed before any data (N/m). Default 1000.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_stiffness: Option<f64>,
    /// Its standard deviation (N/m), the bound of the covariance. Default 1e4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_stiffness_std: Option<f64>,
    /// The standard deviation of `k_e x_e` before any data (N). Default 5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub prior_offset_std: Option<f64>,
    /// `n` until the estimate is confident. Default 0.95.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub default_duty: Option<f64>,
    /// Confident once the map's answer over `k̂ ± 2σ` moves by at most this. Default 0.1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub confidence: Option<f64>,
    /// Dead band of `n` around the map's answer. Default 0.075.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hysteresis: Option<f64>,
    /// Largest change of `n` per period. Default 0.25.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_change: Option<f64>,
    /// Samples with `|F̃|` below this (N) are not regressed on (for a unilateral wall, MODEL
    /// §6a). Default 0: every sample.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact_threshold: Option<f64>,
}

/// `[controller.supervisor]`: every key optional (MODEL §12a gives the defaults).
#[derive(Debug, Clone, Copy, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SupervisorDoc {
    /// A period rings when its force-difference energy exceeds this many times the noise's.
    /// Default 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub threshold: Option<f64>,
    /// An absolute allowance on the energy (N²). Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floor: Option<f64>,
    /// Ringing periods in a row before the cap on `n` drops. Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trip_periods: Option<u32>,
    /// An energy this many times the ringing threshold drops the cap to 0 at once. Default 8.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub severe: Option<f64>,
    /// The sustained-ringing level, × the noise's `2σ²` (plus `floor`). Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sustain: Option<f64>,
    /// Periods in a row above the sustained level before the cap drops. Default 5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sustain_periods: Option<u32>,
    /// How far the cap drops. Default 0.25.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_down: Option<f64>,
    /// Quiet periods in a row before the cap rises. Default 5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub release_periods: Option<u32>,
    /// How far the cap rises. Default 0.1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_up: Option<f64>,
}

/// `controller.full_duty`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FullDutyDoc {
    /// `n = 1` is pure admittance.
    Admittance,
    /// `n = 1` restarts the admittance model from the transfer every period.
    Reset,
}

/// `[environment]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDoc {
    /// `k_e(t)`: a number (N/m) or a profile table.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<StiffnessDoc>,
    /// α, the arm's wall inclination (degrees): normal `(cos α, −sin α)`. Default 45.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_deg: Option<f64>,
    /// The contact law (MODEL §6a). Default `"bilateral"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<ContactDoc>,
    /// `c_e` (spring-damper, N s/m) or `λ` (Hunt–Crossley); unilateral contacts only. Default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub damping: Option<f64>,
    /// `p`, the Hunt–Crossley exponent; `contact = "hunt_crossley"` only. Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// The wall's distance from the robot's start along the normal (m); unilateral contacts
    /// only. Default 0.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gap: Option<f64>,
}

/// `environment.contact`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactDoc {
    /// The thesis's bilateral spring (it pulls too), in contact at the start.
    Bilateral,
    /// A unilateral linear spring-damper, clipped at zero.
    SpringDamper,
    /// Hunt–Crossley, `k_e δ^p + λ δ^p δ̇`, clipped at zero.
    HuntCrossley,
}

/// A stiffness: a constant (a number) or a profile (a table with `kind`).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum StiffnessDoc {
    /// `stiffness = 1300`.
    Constant(f64),
    /// `stiffness = { kind = "…", … }`.
    Profile(StiffnessProfileDoc),
}

impl<'de> Deserialize<'de> for StiffnessDoc {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        match v {
            toml::Value::Integer(i) => Ok(StiffnessDoc::Constant(i as f64)),
            toml::Value::Float(x) => Ok(StiffnessDoc::Constant(x)),
            toml::Value::Table(_) => StiffnessProfileDoc::deserialize(v)
                .map(StiffnessDoc::Profile)
                .map_err(|e| D::Error::custom(e.message())),
            other => Err(D::Error::custom(format!(
                "expected a number (N/m) or a profile table {{ kind = \"piecewise\" | \"exponential\" | \"exponentials\" | \"ramp\", … }}, found {}",
                other.type_str()
            ))),
        }
    }
}

/// A time-varying stiffness (N/m, s).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum StiffnessProfileDoc {
    /// Constant, written as a table.
    Constant {
        /// The stiffness (N/m).
        value: f64,
    },
    /// `values[i]` from `times[i]` on; `values[0]` before `times[0]`.
    Piecewise {
        /// Switching times (s), increasing.
        times: Vec<f64>,
        /// Levels (N/m).
        values: Vec<f64>,
    },
    /// `from` before `start`, then `to + (from − to)·exp(−(t − start)/tau)`.
    Exponential {
        /// Initial stiffness (N/m).
        from: f64,
        /// Asymptotic stiffness (N/m).
        to: f64,
        /// Start of the change (s).
        #[serde(default)]
        start: f64,
        /// Time constant (s).
        tau: f64,
    },
    /// `initial` before `times[0]`; from `times[i]` on, relaxes with time constant `tau`
    /// towards `values[i]` (continuous).
    Exponentials {
        /// Stiffness before `times[0]` (N/m).
        initial: f64,
        /// Times the target changes (s), increasing.
        times: Vec<f64>,
        /// Targets (N/m).
        values: Vec<f64>,
        /// Time constant (s).
        tau: f64,
    },
    /// Linear from `from` at `start` to `to` at `end`.
    Ramp {
        /// Stiffness before `start` (N/m).
        from: f64,
        /// Stiffness after `end` (N/m).
        to: f64,
        /// Start of the change (s).
        #[serde(default)]
        start: f64,
        /// End of the change (s).
        end: f64,
    },
}

/// `[command]`: the commanded virtual position along the controlled direction (m, s); `kind`
/// defaults to `"step"`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum CommandDoc {
    /// A step of `amplitude` at `start`.
    Step {
        /// Height (m). Default 0.5.
        #[serde(skip_serializing_if = "Option::is_none")]
        amplitude: Option<f64>,
        /// Time (s). Default 0.
        #[serde(skip_serializing_if = "Option::is_none")]
        start: Option<f64>,
    },
    /// A linear rise to `amplitude` over `rise`.
    Ramp {
        /// Final value (m).
        amplitude: f64,
        /// Start time (s). Default 0.
        #[serde(default)]
        start: f64,
        /// Rise duration (s).
        rise: f64,
    },
    /// Up to `amplitude` over `rise`, back to 0 over `fall` (default: `rise`).
    Triangle {
        /// Peak (m).
        amplitude: f64,
        /// Start time (s). Default 0.
        #[serde(default)]
        start: f64,
        /// Rise duration (s).
        rise: f64,
        /// Fall duration (s).
        #[serde(skip_serializing_if = "Option::is_none")]
        fall: Option<f64>,
    },
    /// Up over `rise`, hold for `hold`, down over `fall` (default: `rise`).
    Trapezoid {
        /// Plateau (m).
        amplitude: f64,
        /// Start time (s). Default 0.
        #[serde(default)]
        start: f64,
        /// Rise duration (s).
        rise: f64,
        /// Plateau duration (s).
        hold: f64,
        /// Fall duration (s).
        #[serde(skip_serializing_if = "Option::is_none")]
        fall: Option<f64>,
    },
    /// Consecutive steps: `values[i]` from `times[i]` on.
    Steps {
        /// Step times (s), increasing.
        times: Vec<f64>,
        /// Levels (m).
        values: Vec<f64>,
    },
}

impl Default for CommandDoc {
    fn default() -> Self {
        CommandDoc::Step {
            amplitude: None,
            start: None,
        }
    }
}

/// `[sensor]`: the force sensor.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SensorDoc {
    /// `T_d`, the force measurement delay (s). Default 0.002.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
    /// `σ`, the force noise standard deviation per component (N). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<f64>,
    /// An injected sensor fault, for testing the safety layer.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub glitch: Option<GlitchDoc>,
}

/// `[sensor.glitch]`: the measured force reads NaN (`kind = "nan"`) or freezes at its value
/// (`kind = "freeze"`, a stale measurement) from `start` for `duration` seconds.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GlitchDoc {
    /// `"nan"` or `"freeze"`.
    pub kind: GlitchKindDoc,
    /// When the fault starts (s).
    pub start: f64,
    /// How long it lasts (s).
    pub duration: f64,
}

/// What an injected sensor fault does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GlitchKindDoc {
    /// The force reads NaN.
    Nan,
    /// The force freezes (stale).
    Freeze,
}
