//! Corridors, the rules of the trial and the planner's tunables.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::colour::Colour;

/// Altitude corridors for UAV transit legs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Corridors {
    /// Available altitudes, any order (sorted on use).
    pub altitudes_m: Vec<f64>,
    /// Crossing agents keep at least this much vertical distance; corridors must be this far apart.
    pub min_vertical_separation_m: f64,
    /// Which corridor a leg without a brick prefers.
    pub unladen: UnladenRule,
    /// Two legs closer than this in plan conflict, and must not share a corridor.
    pub crossing_clearance_m: f64,
    /// The corridor (one of `altitudes_m`) a laden leg carrying this colour prefers; colours not
    /// listed follow the weight rule.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub by_colour: BTreeMap<Colour, f64>,
}

impl Default for Corridors {
    fn default() -> Self {
        Self {
            // 2.5 m apart: the rule's 2 m and room for two GPS heights each off by three of
            // their 8 cm sigmas (see the validation's corridor-margin warning).
            altitudes_m: vec![3.0, 5.5, 8.0],
            min_vertical_separation_m: 2.5,
            unladen: UnladenRule::Highest,
            crossing_clearance_m: 3.0,
            by_colour: BTreeMap::new(),
        }
    }
}

/// Corridor preference of a flight without a brick. Laden flights always prefer lower corridors
/// for heavier bricks (the seed's weight rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnladenRule {
    /// Unladen UAVs fly high, above every laden one.
    Highest,
    /// Unladen UAVs fly low (shortest climbs).
    Lowest,
}

/// The trial's rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rules {
    pub time_limit_secs: f64,
    pub uav_speed_limit_mps: f64,
    pub ugv_speed_limit_mps: f64,
    pub scoring: ScoringRule,
    /// The multiset every non-orange layer is a permutation of.
    pub layer_recipe: Vec<Colour>,
    pub orange_per_layer: u32,
    /// A vehicle must lift a brick with at least this thrust-to-weight (or payload) margin.
    pub min_lift_margin: f64,
    /// Smallest gap between bricks, and at each end of a run.
    pub min_gap_m: f64,
    /// Minimum 3D distance between UAVs the supervisor keeps.
    pub min_uav_separation_m: f64,
    /// Whether UAVs may lay bricks on the UGV wall, taken from the UGV pile, once nothing is
    /// left for them on their own (the challenge: no, each wall is its vehicles').
    pub uavs_may_lay_ugv_wall: bool,
}

impl Default for Rules {
    fn default() -> Self {
        use Colour::{Blue, Green, Red};
        Self {
            time_limit_secs: 30.0 * 60.0,
            uav_speed_limit_mps: 15.0 / 3.6,
            ugv_speed_limit_mps: 30.0 / 3.6,
            scoring: ScoringRule::default(),
            layer_recipe: vec![Red, Red, Red, Red, Green, Green, Blue],
            orange_per_layer: 2,
            min_lift_margin: 1.3,
            min_gap_m: 0.02,
            min_uav_separation_m: 2.0,
            uavs_may_lay_ugv_wall: false,
        }
    }
}

/// How a laid brick is scored. No official rule exists for misplaced bricks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScoringRule {
    pub kind: ScoringKind,
    /// How far a brick's centre may be from its slot's.
    pub position_tolerance_m: f64,
    /// How far its heading may be from the slot's (end for end the same).
    pub yaw_tolerance_deg: f64,
    /// How far it may lean: one of its faces along its length within this of lying flat. A
    /// brick that came to rest propped on a channel's edge or on another brick does not sit in
    /// its slot, however near its centre is.
    pub tilt_tolerance_deg: f64,
}

impl Default for ScoringRule {
    fn default() -> Self {
        Self {
            kind: ScoringKind::SlotAndColour,
            position_tolerance_m: 0.1,
            yaw_tolerance_deg: 10.0,
            tilt_tolerance_deg: 10.0,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ScoringKind {
    /// A brick scores only in its own slot, in the right colour, within tolerance.
    SlotAndColour,
    /// A brick of the right colour anywhere in the right layer of the right run scores.
    ColourInLayer,
}

/// The planner's tunables (the seed's gains and kernel, timeouts, fault policy).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// k_tr in Cst_tr = k_tr * |loc_target - loc_current|, per metre.
    pub k_tr: f64,
    /// Weight of the pickup score matrix entry in the pick cost.
    pub k_spot: f64,
    /// Weight of the points gained against the pick cost.
    pub k_points: f64,
    /// The cross kernel: value at the selected spot, on its row and column, elsewhere.
    pub kernel_centre: f64,
    pub kernel_cross: f64,
    pub kernel_other: f64,
    /// Placement cost per layer above the first, and per slot index along the run.
    pub k_place_layer: f64,
    pub k_place_index: f64,
    /// Placement cost per other agent within `hindrance_radius_m` of the slot.
    pub k_place_hindrance: f64,
    pub hindrance_radius_m: f64,
    /// Slots within a layer are laid in order from the run's start (edge-based placement).
    pub sequential_within_layer: bool,
    pub heartbeat_timeout_secs: f64,
    /// Failed picks at one spot before it is rested.
    pub pick_retry_limit: u32,
    pub spot_rest_secs: f64,
    /// An assigned task not engaged by then is taken back.
    pub engage_timeout_secs: f64,
    /// Agents involved in a collision are held this long (0: until the operator releases them).
    pub collision_hold_secs: f64,
    /// A brick dropped during a failed place, reported intact, becomes a pickup spot.
    pub recover_dropped_bricks: bool,
    /// Bricks a UGV loads at its pile before it drives to its wall (up to its deck's capacity;
    /// more while none it holds may be laid yet). Default 3: a full deck of 4 crowds the arm's
    /// ways on and off it, and the trials lay fewer bricks (README, Figures).
    pub ugv_trip_load: u32,
    pub separation: SeparationParams,
    pub exploration: ExplorationParams,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            k_tr: 1.0,
            k_spot: 2.0,
            k_points: 3.0,
            kernel_centre: 5.0,
            kernel_cross: 3.0,
            kernel_other: 1.0,
            k_place_layer: 5.0,
            k_place_index: 0.5,
            k_place_hindrance: 10.0,
            hindrance_radius_m: 3.0,
            sequential_within_layer: true,
            heartbeat_timeout_secs: 3.0,
            pick_retry_limit: 2,
            spot_rest_secs: 20.0,
            engage_timeout_secs: 60.0,
            collision_hold_secs: 10.0,
            recover_dropped_bricks: true,
            ugv_trip_load: 3,
            separation: SeparationParams::default(),
            exploration: ExplorationParams::default(),
        }
    }
}

/// Conflict prediction for the separation supervisor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SeparationParams {
    pub horizon_secs: f64,
    pub step_secs: f64,
    /// Two agents conflict when closer than this horizontally and `min_vertical_m` vertically
    /// (more than the corridors' 2 m spacing, so two crossing in neighbouring corridors keep
    /// apart in plan too, whatever their altitude error). 3 m: over 32 seeds 2.5 m let three
    /// transit episodes come under 1.5 m (worst 1.06 m); 3 m none (worst 1.64 m).
    pub min_horizontal_m: f64,
    pub min_vertical_m: f64,
    /// ... or closer than this in 3D: the rules' distance with room for tracking error, so two
    /// UAVs crossing in corridors exactly 2 m apart do not cross right over one another.
    pub min_distance_m: f64,
}

impl Default for SeparationParams {
    fn default() -> Self {
        Self {
            horizon_secs: 4.0,
            step_secs: 0.25,
            min_horizontal_m: 3.0,
            min_vertical_m: 2.4,
            min_distance_m: 2.3,
        }
    }
}

/// Lawn-mower exploration before the piles and walls are known.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExplorationParams {
    /// Skip exploration and trust the mission's layout.
    pub layout_known: bool,
    pub altitude_m: f64,
    /// Fraction of the camera's ground footprint shared by neighbouring tracks.
    pub overlap: f64,
}

impl Default for ExplorationParams {
    fn default() -> Self {
        Self {
            layout_known: false,
            altitude_m: 10.0,
            overlap: 0.2,
        }
    }
}

/// The simulated world's settings: physics step, sensor noise and gripper faults. They belong to
/// the mission so that a run is reproduced from its file and seed alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimulationParams {
    /// Fixed physics and low-level control rate.
    pub step_hz: f64,
    /// Iterations of the rigid-body solver in each step (rapier's substeps, each solving every
    /// contact and joint once): more hold stacks and grips stiffer, at a cost in speed.
    pub solver_iterations: u32,
    /// Standard deviation of each horizontal axis of a GPS-like position estimate.
    pub gps_sigma_xy_m: f64,
    pub gps_sigma_z_m: f64,
    pub camera_noise: CameraNoise,
    /// Chance that an electro-permanent magnet fails to hold when switched on over a plate.
    pub magnet_attach_fail_prob: f64,
    /// Largest gap between the gripper face and a plate at which the magnet still grips.
    pub magnet_reach_m: f64,
    /// One-way delay of the radio link between the ground station and each vehicle.
    pub link_latency_secs: f64,
    /// Chance that a message on the link is lost.
    pub link_loss_prob: f64,
    /// How often each vehicle sends its heartbeat and telemetry.
    pub telemetry_period_secs: f64,
}

impl Default for SimulationParams {
    fn default() -> Self {
        Self {
            step_hz: 200.0,
            solver_iterations: 4,
            gps_sigma_xy_m: 0.05,
            gps_sigma_z_m: 0.08,
            camera_noise: CameraNoise::default(),
            magnet_attach_fail_prob: 0.0,
            magnet_reach_m: 0.02,
            link_latency_secs: 0.05,
            link_loss_prob: 0.01,
            telemetry_period_secs: 0.5,
        }
    }
}

/// Noise on what the oracle perception reports, as a real detector would see it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CameraNoise {
    pub centre_sigma_px: f64,
    pub yaw_sigma_deg: f64,
    /// Relative standard deviation of a blob's area.
    pub area_sigma: f64,
    /// Chance that a frame yields no detection although the target is in view.
    pub dropout_prob: f64,
}

impl Default for CameraNoise {
    fn default() -> Self {
        Self {
            centre_sigma_px: 0.5,
            yaw_sigma_deg: 0.5,
            area_sigma: 0.01,
            dropout_prob: 0.02,
        }
    }
}
