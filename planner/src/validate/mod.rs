//! Mission validation: every problem the planner, the sim or the operator would trip on later,
//! found up front and located. Shared by `mason validate` and the editor.

use glam::DVec2;
use serde::Serialize;

use crate::colour::{Colour, WallKind};
use crate::geometry::Rect;
use crate::layout::{Layout, Slot};
use crate::mission::{Mission, VehicleModel};
use crate::reach;

mod fields;
mod ranges;
mod strategy;

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Warning,
    Error,
}

impl std::fmt::Display for Severity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Severity::Warning => "warning",
            Severity::Error => "error",
        })
    }
}

/// One finding: a stable code, a severity, the field it concerns and what is wrong.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    pub code: &'static str,
    pub severity: Severity,
    /// Path of the field in the mission file, e.g. `uav_pile.rows` or `pattern[3]`.
    pub field: String,
    /// Index of the pattern line concerned, so a caller can point into the pattern file.
    pub pattern_line: Option<usize>,
    pub message: String,
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} [{}] {}: {}",
            self.severity, self.code, self.field, self.message
        )
    }
}

/// True when any diagnostic is an error (errors block a run, warnings do not).
pub fn has_errors(diagnostics: &[Diagnostic]) -> bool {
    diagnostics.iter().any(|d| d.severity == Severity::Error)
}

struct Findings(Vec<Diagnostic>);

impl Findings {
    fn push(&mut self, code: &'static str, severity: Severity, field: impl Into<String>, message: String) {
        self.0.push(Diagnostic {
            code,
            severity,
            field: field.into(),
            pattern_line: None,
            message,
        });
    }

    fn pattern(&mut self, code: &'static str, index: usize, message: String) {
        self.0.push(Diagnostic {
            code,
            severity: Severity::Error,
            field: format!("pattern[{index}]"),
            pattern_line: Some(index),
            message,
        });
    }
}

/// Checks a whole mission. Errors mean the trial cannot be run as given.
pub fn validate(mission: &Mission) -> Vec<Diagnostic> {
    let mut f = Findings(Vec::new());
    check_shapes(mission, &mut f);
    check_simulation(mission, &mut f);
    ranges::check_rules(mission, &mut f);
    ranges::check_presets(mission, &mut f);
    ranges::check_pile_rows(mission, &mut f);
    ranges::check_planner(mission, &mut f);
    ranges::check_models(mission, &mut f);
    ranges::check_cascade(mission, &mut f);
    strategy::check_strategy(mission, &mut f);
    fields::check_site(mission, &mut f);
    fields::check_model_vectors(mission, &mut f);
    // Geometry below divides by these; stop before it would mislead.
    if has_errors(&f.0) {
        return f.0;
    }
    let layout = Layout::new(mission);
    check_pattern(mission, &layout, &mut f);
    check_piles(mission, &mut f);
    check_vehicles(mission, &mut f);
    check_corridors(mission, &mut f);
    check_footprints(mission, &layout, &mut f);
    check_ugv_reach(mission, &layout, &mut f);
    strategy::check_zone_clear_of_arm(mission, &layout, &mut f);
    f.0
}

/// True when the mission's shapes and rates are sound enough to lay out (what the checks after
/// them, and [`Layout::new`], divide by), whatever else is wrong with it.
pub fn layout_ready(mission: &Mission) -> bool {
    let mut f = Findings(Vec::new());
    check_shapes(mission, &mut f);
    check_simulation(mission, &mut f);
    !has_errors(&f.0)
}

fn check_shapes(m: &Mission, f: &mut Findings) {
    let mut lengths = vec![
        ("uav_pile.base_length_m".to_string(), m.uav_pile.base_length_m),
        (
            "uav_pile.channel_spacing_m".to_string(),
            m.uav_pile.channel_spacing_m,
        ),
        ("uav_wall.facade_height_m".to_string(), m.uav_wall.facade_height_m),
    ];
    lengths.extend((0..3).map(|i| (format!("arena.size_m[{i}]"), m.arena.size_m[i])));
    for (field, value) in lengths {
        ranges::positive(f, field, value, "a length");
    }
    fields::check_counts(m, f);
    for colour in Colour::ALL {
        let b = m.bricks.get(colour);
        for (name, value) in [
            ("length_m", b.length_m),
            ("width_m", b.width_m),
            ("height_m", b.height_m),
            ("mass_kg", b.mass_kg),
        ] {
            ranges::positive(f, format!("bricks.{colour}.{name}"), value, "a size or mass");
        }
        if b.plates.is_empty() {
            f.push(
                "no-plate",
                Severity::Error,
                format!("bricks.{colour}.plates"),
                "a brick needs at least one white plate to be gripped".into(),
            );
        }
    }
    for (wall, section) in [(WallKind::Uav, "uav_wall"), (WallKind::Ugv, "ugv_wall")] {
        let (runs, _) = m.wall_shape(wall);
        let runs_field = format!("{section}.{}s", wall.run_noun());
        let orange_field = format!("{section}.orange_{}", wall.run_noun());
        if runs == 0 {
            f.push(
                "not-positive",
                Severity::Error,
                runs_field,
                format!("the {wall} has no {}s", wall.run_noun()),
            );
        }
        let orange = m.orange_run(wall);
        if orange > runs {
            f.push(
                "no-such-run",
                Severity::Error,
                orange_field,
                format!(
                    "{} {orange} is reserved for orange, but the {wall} has {runs}",
                    wall.run_noun()
                ),
            );
        }
    }
    if m.ugv_wall.segments.len() > 2 {
        f.push(
            "ugv-wall-shape",
            Severity::Error,
            "ugv_wall.segments",
            format!(
                "has {} segments, expected 1 or 2 (an L)",
                m.ugv_wall.segments.len()
            ),
        );
    }
    for (i, row) in m.uav_pile.rows.iter().enumerate() {
        if row.count == 0 {
            f.push(
                "not-positive",
                Severity::Warning,
                format!("uav_pile.rows[{i}].count"),
                "an empty row".into(),
            );
        }
    }
}

fn check_simulation(m: &Mission, f: &mut Findings) {
    let s = &m.simulation;
    let n = &s.camera_noise;
    let non_negative = [
        ("simulation.gps_sigma_xy_m", s.gps_sigma_xy_m),
        ("simulation.gps_sigma_z_m", s.gps_sigma_z_m),
        ("simulation.magnet_reach_m", s.magnet_reach_m),
        ("simulation.link_latency_secs", s.link_latency_secs),
        ("simulation.camera_noise.centre_sigma_px", n.centre_sigma_px),
        ("simulation.camera_noise.yaw_sigma_deg", n.yaw_sigma_deg),
        ("simulation.camera_noise.area_sigma", n.area_sigma),
    ];
    for (field, value) in non_negative {
        ranges::non_negative(f, field.into(), value, "a value");
    }
    ranges::positive(
        f,
        "simulation.telemetry_period_secs".into(),
        s.telemetry_period_secs,
        "a period",
    );
    if !(s.step_hz >= 50.0 && s.step_hz <= 2000.0) {
        f.push(
            "step-rate",
            Severity::Error,
            "simulation.step_hz",
            format!(
                "is {}, expected 50 to 2000 (the rotor and rate loops need at least 50 Hz)",
                s.step_hz
            ),
        );
    }
    if !(1..=16).contains(&s.solver_iterations) {
        f.push(
            "solver-iterations",
            Severity::Error,
            "simulation.solver_iterations",
            format!("is {}, expected 1 to 16", s.solver_iterations),
        );
    }
    for (field, p) in [
        ("simulation.magnet_attach_fail_prob", s.magnet_attach_fail_prob),
        ("simulation.camera_noise.dropout_prob", n.dropout_prob),
        ("simulation.link_loss_prob", s.link_loss_prob),
    ] {
        if !(0.0..=1.0).contains(&p) {
            f.push(
                "not-probability",
                Severity::Error,
                field,
                format!("is {p}, expected a probability from 0 to 1"),
            );
        }
    }
    check_scoring(m, f);
}

/// The scoring rule's tolerances: a brick must be able to score, and an angle past a right
/// angle would let a brick across its slot, or on its end, count.
fn check_scoring(m: &Mission, f: &mut Findings) {
    let r = &m.rules.scoring;
    if !(r.position_tolerance_m > 0.0 && r.position_tolerance_m.is_finite()) {
        f.push(
            "scoring-tolerance",
            Severity::Error,
            "rules.scoring.position_tolerance_m",
            format!("is {}, expected a positive distance", r.position_tolerance_m),
        );
    }
    for (field, deg) in [
        ("rules.scoring.yaw_tolerance_deg", r.yaw_tolerance_deg),
        ("rules.scoring.tilt_tolerance_deg", r.tilt_tolerance_deg),
    ] {
        if !(deg > 0.0 && deg < 90.0) {
            f.push(
                "scoring-tolerance",
                Severity::Error,
                field,
                format!("is {deg}, expected an angle above 0 and below 90 degrees"),
            );
        }
    }
}

fn check_pattern(m: &Mission, layout: &Layout, f: &mut Findings) {
    let recipe = {
        let mut r = m.rules.layer_recipe.clone();
        r.sort();
        r
    };
    for wall in WallKind::ALL {
        let (runs, layers) = m.wall_shape(wall);
        let orange_run = m.orange_run(wall);
        for run in 1..=runs {
            for layer in 1..=layers {
                if m.pattern.line_index(wall, run, layer).is_none() {
                    f.push(
                        "pattern-missing-line",
                        Severity::Error,
                        "pattern",
                        format!("no line for \"{} {run}, Layer {layer}\"", wall.pattern_word()),
                    );
                }
            }
        }
        for (index, line) in m.pattern.lines.iter().enumerate().filter(|(_, l)| l.wall == wall) {
            if line.run > runs || line.layer > layers {
                f.pattern(
                    "pattern-no-such-run",
                    index,
                    format!(
                        "\"{} {}, Layer {}\" does not exist: the {wall} has {runs} {}s of {layers} layers",
                        wall.pattern_word(),
                        line.run,
                        line.layer,
                        wall.run_noun()
                    ),
                );
                continue;
            }
            let name = format!("{} {}, Layer {}", wall.pattern_word(), line.run, line.layer);
            if line.run == orange_run {
                let n = line.bricks.len() as u32;
                if line.bricks.iter().any(|c| *c != Colour::Orange) || n != m.rules.orange_per_layer {
                    f.pattern(
                        "layer-colours",
                        index,
                        format!(
                            "{name} is reserved for orange: expected {} ORANGE, found {}",
                            m.rules.orange_per_layer,
                            words(&line.bricks)
                        ),
                    );
                }
            } else if line.bricks.contains(&Colour::Orange) {
                f.pattern(
                    "layer-colours",
                    index,
                    format!(
                        "{name}: orange bricks belong only in {} {orange_run}",
                        wall.pattern_word()
                    ),
                );
            } else {
                let mut sorted = line.bricks.clone();
                sorted.sort();
                if sorted != recipe {
                    f.pattern(
                        "layer-colours",
                        index,
                        format!(
                            "{name}: expected an order of {}, found {}",
                            words(&recipe),
                            words(&line.bricks)
                        ),
                    );
                }
            }
            if let Some(run) = layout.run(wall, line.run) {
                let total: f64 = line.bricks.iter().map(|c| m.bricks.get(*c).length_m).sum();
                let needed = total + m.rules.min_gap_m * (line.bricks.len() as f64 + 1.0);
                if needed > run.usable_m() + 1e-9 {
                    let corner = if run.corner_clear_m > 0.0 {
                        format!(" less the {:.2} m its corner keeps clear", run.corner_clear_m)
                    } else {
                        String::new()
                    };
                    f.pattern(
                        "layer-overflow",
                        index,
                        format!(
                            "{name}: {:.2} m of brick plus {} gaps of {:.2} m is {needed:.2} m, longer than the {:.2} m {}{corner}",
                            total,
                            line.bricks.len() + 1,
                            m.rules.min_gap_m,
                            run.length_m,
                            wall.run_noun()
                        ),
                    );
                }
            }
        }
    }
    for slot in layout.slots.iter().filter(|s| s.layer > 1) {
        if !is_supported(layout, slot) {
            f.pattern(
                "unsupported-brick",
                slot.pattern_line,
                format!(
                    "{} {}, Layer {}, brick {} ({}) is not supported by the layer below: its centre at {:.2} m along the {} is not over a brick",
                    slot.wall.pattern_word(),
                    slot.run,
                    slot.layer,
                    slot.index + 1,
                    slot.colour,
                    (slot.start_m + slot.end_m) / 2.0,
                    slot.wall.run_noun()
                ),
            );
        }
    }
}

/// A brick is supported when its centre lies within the span of the bricks under it: it may
/// bridge a gap, but not overhang the layer's end or a hole wider than itself.
fn is_supported(layout: &Layout, slot: &Slot) -> bool {
    let centre = (slot.start_m + slot.end_m) / 2.0;
    let below = slot.supports.iter().map(|s| layout.slot(*s));
    let (lo, hi) = below.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
        (lo.min(b.start_m), hi.max(b.end_m))
    });
    lo <= centre && centre <= hi
}

fn words(colours: &[Colour]) -> String {
    if colours.is_empty() {
        return "nothing".into();
    }
    colours
        .iter()
        .map(|c| c.pattern_word())
        .collect::<Vec<_>>()
        .join(" ")
}

fn check_piles(m: &Mission, f: &mut Findings) {
    for colour in Colour::ALL {
        let need = m.pattern.count(WallKind::Uav, colour) as u32;
        let have = m.uav_pile.count(colour);
        if have < need {
            f.push(
                "pile-short",
                Severity::Error,
                "uav_pile.rows",
                format!("the UAV pile has {have} {colour} bricks, the UAV wall pattern needs {need}"),
            );
        }
        let need = m.pattern.count(WallKind::Ugv, colour) as u32;
        let have = m.ugv_pile.count(colour);
        if have < need {
            f.push(
                "pile-short",
                Severity::Error,
                "ugv_pile.blocks",
                format!("the UGV pile has {have} {colour} bricks, the UGV wall pattern needs {need}"),
            );
        }
    }
}

fn check_vehicles(m: &Mission, f: &mut Findings) {
    let margin = m.rules.min_lift_margin;
    for (agent, vehicle) in &m.vehicles {
        if !m.presets.contains_key(&vehicle.preset) {
            let known: Vec<&str> = m.presets.keys().map(String::as_str).collect();
            f.push(
                "unknown-preset",
                Severity::Error,
                format!("vehicles.{agent}.preset"),
                format!(
                    "unknown preset \"{}\", expected one of {}",
                    vehicle.preset,
                    known.join(", ")
                ),
            );
        }
    }
    for (name, model) in &m.presets {
        let (speed, limit) = match model {
            VehicleModel::Uav(u) => (u.limits.max_horizontal_speed_mps, m.rules.uav_speed_limit_mps),
            VehicleModel::Ugv(u) => (u.limits.max_speed_mps, m.rules.ugv_speed_limit_mps),
        };
        if speed > limit + 1e-9 {
            f.push(
                "speed-limit",
                Severity::Warning,
                format!("presets.{name}.limits"),
                format!(
                    "top speed {speed:.2} m/s is above the rules' {limit:.2} m/s; it will be held to the rule"
                ),
            );
        }
    }
    for wall in WallKind::ALL {
        let fleet: Vec<(&crate::mission::AgentId, &VehicleModel)> = m
            .vehicles
            .keys()
            .filter_map(|a| m.model(a).map(|model| (a, model)))
            .filter(|(_, model)| model.wall() == wall)
            .collect();
        let colours: Vec<Colour> = Colour::ALL
            .into_iter()
            .filter(|c| m.pattern.count(wall, *c) > 0)
            .collect();
        if fleet.is_empty() && !colours.is_empty() {
            f.push(
                "no-vehicle",
                Severity::Error,
                "vehicles",
                format!("the {wall} has bricks to lay but no vehicle of its kind is on the roster"),
            );
            continue;
        }
        for colour in colours {
            let mass = m.bricks.get(colour).mass_kg;
            let best = fleet
                .iter()
                .map(|(_, model)| model.lift_margin(mass))
                .fold(0.0, f64::max);
            if best < margin {
                f.push(
                    "brick-too-heavy",
                    Severity::Error,
                    format!("bricks.{colour}.mass_kg"),
                    format!(
                        "a {mass} kg {colour} brick is too heavy for every vehicle that builds the {wall}: best margin {best:.2}, expected at least {margin:.2}"
                    ),
                );
            } else {
                for (agent, model) in fleet.iter().filter(|(_, model)| model.lift_margin(mass) < margin) {
                    f.push(
                        "brick-too-heavy",
                        Severity::Warning,
                        format!("vehicles.{agent}"),
                        format!(
                            "{agent} cannot carry a {mass} kg {colour} brick (margin {:.2} < {margin:.2}); it will not be given {colour} bricks",
                            model.lift_margin(mass)
                        ),
                    );
                }
            }
        }
    }
}

fn check_corridors(m: &Mission, f: &mut Findings) {
    let mut alts = m.corridors.altitudes_m.clone();
    if alts.is_empty() {
        f.push(
            "no-corridor",
            Severity::Error,
            "corridors.altitudes_m",
            "no corridor: expected at least one altitude".into(),
        );
        return;
    }
    alts.sort_by(f64::total_cmp);
    for alt in &alts {
        if !(*alt > 0.0 && *alt < m.arena.size_m.z) {
            f.push(
                "corridor-outside",
                Severity::Error,
                "corridors.altitudes_m",
                format!(
                    "corridor at {alt} m is outside the arena's 0 to {} m",
                    m.arena.size_m.z
                ),
            );
        }
    }
    let wall_top =
        m.uav_wall.facade_height_m + m.bricks.get(Colour::Red).height_m * f64::from(m.uav_wall.layers);
    if alts[0] <= wall_top {
        f.push(
            "corridor-low",
            Severity::Warning,
            "corridors.altitudes_m",
            format!(
                "the lowest corridor ({} m) is not above the finished UAV wall ({wall_top:.2} m)",
                alts[0]
            ),
        );
    }
    for (colour, alt) in &m.corridors.by_colour {
        if !alts.iter().any(|a| (a - alt).abs() < 1e-9) {
            f.push(
                "corridor-unknown",
                Severity::Error,
                format!("corridors.by_colour.{colour}"),
                format!(
                    "{colour} bricks are given the corridor at {alt} m, which is not one of the corridors ({})",
                    alts.iter().map(|a| format!("{a} m")).collect::<Vec<_>>().join(", ")
                ),
            );
        }
    }
    // Two UAVs on neighbouring corridors, each off its height by three sigmas of its fix,
    // must still keep the rule's separation.
    let margin_m = 2.0 * 3.0 * m.simulation.gps_sigma_z_m;
    let need_m = m.rules.min_uav_separation_m + margin_m;
    for pair in alts.windows(2) {
        let gap = pair[1] - pair[0];
        if gap < need_m - 1e-9 && gap >= m.corridors.min_vertical_separation_m - 1e-9 {
            f.push(
                "corridor-margin",
                Severity::Warning,
                "corridors.altitudes_m",
                format!(
                    "corridors at {} m and {} m are {gap:.2} m apart: with the UAVs' height known to {} m (gps_sigma_z_m), two UAVs on them can come within {:.2} m, under the rules' {} m; expected at least {need_m:.2} m",
                    pair[0],
                    pair[1],
                    m.simulation.gps_sigma_z_m,
                    gap - margin_m,
                    m.rules.min_uav_separation_m
                ),
            );
        }
        if gap < m.corridors.min_vertical_separation_m - 1e-9 {
            f.push(
                "corridor-spacing",
                Severity::Error,
                "corridors.altitudes_m",
                format!(
                    "corridors at {} m and {} m are {gap:.2} m apart, expected at least {} m",
                    pair[0], pair[1], m.corridors.min_vertical_separation_m
                ),
            );
        }
    }
}

/// Every footprint on the ground, by the field that places it: the take-off zone, the two piles
/// and each wall's runs. The editor drags them; validation checks they fit and do not overlap.
pub fn footprints(m: &Mission, layout: &Layout) -> Vec<(String, Vec<Rect>)> {
    let zone = &m.arena.takeoff_zone;
    let uav_pile = Rect::new(
        layout.poses.uav_pile.p_m,
        m.uav_pile.size_m(),
        layout.poses.uav_pile.yaw_rad,
    );
    let ugv_pile = {
        let widths: f64 = m
            .ugv_pile
            .blocks
            .iter()
            .map(|b| b.width_m(m.bricks.get(b.colour).width_m, m.ugv_pile.brick_gap_m))
            .sum::<f64>()
            + m.ugv_pile.block_gap_m * m.ugv_pile.blocks.len().saturating_sub(1) as f64;
        let depth = m
            .ugv_pile
            .blocks
            .iter()
            .map(|b| m.bricks.get(b.colour).length_m)
            .fold(0.0, f64::max);
        Rect::new(
            layout.poses.ugv_pile.p_m,
            DVec2::new(widths, depth),
            layout.poses.ugv_pile.yaw_rad,
        )
    };
    let wall_rects = |wall: WallKind, min_width: f64| -> Vec<Rect> {
        layout
            .runs
            .iter()
            .filter(|r| r.wall == wall)
            .map(|r| {
                let mut rect = r.footprint();
                rect.half_extents_m.y = rect.half_extents_m.y.max(min_width / 2.0);
                rect
            })
            .collect()
    };
    let mut prints = vec![
        (
            "arena.takeoff_zone".into(),
            vec![Rect::new(zone.centre_m, zone.size_m, zone.yaw_deg.to_radians())],
        ),
        ("uav_pile".into(), vec![uav_pile]),
        ("ugv_pile".into(), vec![ugv_pile]),
        (
            "uav_wall".into(),
            wall_rects(WallKind::Uav, m.uav_wall.facade_thickness_m),
        ),
        ("ugv_wall".into(), wall_rects(WallKind::Ugv, 0.0)),
    ];
    // First, so that an overlap is reported on the drop zone, which is what was moved last.
    if let Some(zone) = strategy::zone_footprint(m) {
        prints.insert(0, zone);
    }
    prints
}

fn check_footprints(m: &Mission, layout: &Layout, f: &mut Findings) {
    let arena_max = m.arena.size_m.truncate();
    let prints = footprints(m, layout);
    for (field, rects) in &prints {
        if rects.iter().any(|r| !r.inside_box(DVec2::ZERO, arena_max)) {
            f.push(
                "outside-arena",
                Severity::Error,
                field.clone(),
                format!("reaches outside the {} x {} m arena", arena_max.x, arena_max.y),
            );
        }
    }
    for (i, (a_field, a)) in prints.iter().enumerate() {
        for (b_field, b) in &prints[i + 1..] {
            if a.iter().any(|ra| b.iter().any(|rb| ra.overlaps(rb))) {
                f.push(
                    "overlap",
                    Severity::Error,
                    a_field.clone(),
                    format!("overlaps {b_field}"),
                );
            }
        }
    }
    for (agent, v) in &m.vehicles {
        let p = v.start_m;
        if p.x < 0.0 || p.y < 0.0 || p.x > arena_max.x || p.y > arena_max.y {
            f.push(
                "outside-arena",
                Severity::Error,
                format!("vehicles.{agent}.start_m"),
                format!("start ({}, {}) is outside the arena", p.x, p.y),
            );
        }
    }
}

fn check_ugv_reach(m: &Mission, layout: &Layout, f: &mut Findings) {
    let arms: Vec<_> = m
        .presets
        .iter()
        .filter(|(name, _)| m.vehicles.values().any(|v| &v.preset == *name))
        .filter_map(|(name, model)| match model {
            VehicleModel::Ugv(u) => Some((name, u)),
            VehicleModel::Uav(_) => None,
        })
        .collect();
    for slot in layout.slots.iter().filter(|s| s.wall == WallKind::Ugv) {
        let Some(run) = layout.run(WallKind::Ugv, slot.run) else {
            continue;
        };
        let others: Vec<_> = layout
            .runs
            .iter()
            .filter(|r| r.wall == WallKind::Ugv && r.number != run.number)
            .collect();
        let height = m.bricks.get(slot.colour).height_m;
        if !arms.is_empty()
            && !arms
                .iter()
                .any(|(_, ugv)| reach::base_pose_for(ugv, run, &others, slot, height).is_some())
        {
            f.pattern(
                "ugv-reach",
                slot.pattern_line,
                format!(
                    "Segment {}, Layer {}, brick {} ({}) at {:.2} m high is out of the arm's reach from every base pose beside the wall",
                    slot.run,
                    slot.layer,
                    slot.index + 1,
                    slot.colour,
                    slot.pose.p_m.z + height / 2.0
                ),
            );
        }
    }
}

#[cfg(test)]
mod tests;
