//! Editing a mission: every change is an [`Edit`] command applied to a [`Document`], which keeps
//! the undo and redo history, knows whether it differs from what was last saved, and validates
//! after every edit. The editor in the app is a view over this; nothing here knows of a GUI.

use std::collections::BTreeMap;

use crate::colour::{Colour, WallKind};
use crate::mission::{
    AgentId, BrickTypes, Corridors, Mission, Rules, StrategyParams, UavPile, UavWall, UgvPile, UgvWall,
    Vehicle, VehicleModel, Zone,
};
use crate::pattern::{Pattern, PatternLine};
use crate::validate::{self, Diagnostic};

/// Edits kept for undo; older ones are forgotten.
pub const UNDO_DEPTH: usize = 500;

/// One layer of one run of a wall: a line of the pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LayerRef {
    pub wall: WallKind,
    /// 1-based channel or segment.
    pub run: u32,
    /// 1-based layer, 1 at the bottom.
    pub layer: u32,
}

impl std::fmt::Display for LayerRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} {}, Layer {}",
            self.wall.pattern_word(),
            self.run,
            self.layer
        )
    }
}

/// A change to a mission. Pattern edits say what they do to a layer; the other sections are
/// replaced whole, which is what a form or a drag in the 3D view produces.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    SetBrick {
        at: LayerRef,
        index: usize,
        colour: Colour,
    },
    /// Inserts before `index` (`index` = the layer's length appends). A layer the pattern lacks
    /// is created.
    InsertBrick {
        at: LayerRef,
        index: usize,
        colour: Colour,
    },
    DeleteBrick {
        at: LayerRef,
        index: usize,
    },
    /// Moves the brick at `from` so that it ends up at `to`.
    MoveBrick {
        at: LayerRef,
        from: usize,
        to: usize,
    },
    /// Replaces the layer `to` with a copy of `from`.
    CopyLayer {
        from: LayerRef,
        to: LayerRef,
    },
    /// Draws the layer with the organisers' generator.
    RandomLayer {
        at: LayerRef,
        seed: u64,
    },
    /// A whole pattern: an imported file or a generated one.
    Pattern(Pattern),
    UavPile(UavPile),
    UgvPile(UgvPile),
    Corridors(Corridors),
    UavWall(UavWall),
    UgvWall(UgvWall),
    TakeoffZone(Zone),
    Vehicles(BTreeMap<AgentId, Vehicle>),
    Presets(BTreeMap<String, VehicleModel>),
    Bricks(BrickTypes),
    Name(String),
    Seed(u64),
    Rules(Rules),
    /// The collaboration strategy and its drop zone.
    Strategy(StrategyParams),
}

/// An edit that does not fit the mission it is applied to.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    #[error("{at} has no brick {index} (it has {len})", index = .index + 1)]
    NoSuchBrick { at: LayerRef, index: usize, len: usize },
    #[error("the pattern has no line for {0}")]
    NoSuchLayer(LayerRef),
    #[error("{at}: {len} bricks, so a brick cannot be inserted at position {index}", index = .index + 1)]
    BadInsert { at: LayerRef, index: usize, len: usize },
}

impl Edit {
    /// What the edit does, for the undo and redo buttons.
    pub fn label(&self) -> String {
        match self {
            Edit::SetBrick { at, index, colour } => {
                format!("set {at}, brick {} to {}", index + 1, colour.pattern_word())
            }
            Edit::InsertBrick { at, index, colour } => {
                format!("insert {} at {at}, brick {}", colour.pattern_word(), index + 1)
            }
            Edit::DeleteBrick { at, index } => format!("delete {at}, brick {}", index + 1),
            Edit::MoveBrick { at, from, to } => {
                format!("move {at}, brick {} to position {}", from + 1, to + 1)
            }
            Edit::CopyLayer { from, to } => format!("copy {from} to {to}"),
            Edit::RandomLayer { at, seed } => format!("draw {at} at random (seed {seed})"),
            Edit::Pattern(_) => "replace the pattern".into(),
            Edit::UavPile(_) => "edit the UAV pile".into(),
            Edit::UgvPile(_) => "edit the UGV pile".into(),
            Edit::Corridors(_) => "edit the corridors".into(),
            Edit::UavWall(_) => "edit the UAV wall".into(),
            Edit::UgvWall(_) => "edit the UGV wall".into(),
            Edit::TakeoffZone(_) => "edit the take-off zone".into(),
            Edit::Vehicles(_) => "edit the roster".into(),
            Edit::Presets(_) => "edit the vehicle presets".into(),
            Edit::Bricks(_) => "edit the brick types".into(),
            Edit::Name(_) => "rename the mission".into(),
            Edit::Seed(_) => "change the seed".into(),
            Edit::Rules(_) => "change the rules".into(),
            Edit::Strategy(_) => "edit the strategy".into(),
        }
    }

    /// Edits with the same key within one gesture (a drag) merge into one undo step.
    fn merge_key(&self) -> Option<&'static str> {
        Some(match self {
            Edit::UavPile(_) => "uav_pile",
            Edit::UgvPile(_) => "ugv_pile",
            Edit::Corridors(_) => "corridors",
            Edit::UavWall(_) => "uav_wall",
            Edit::UgvWall(_) => "ugv_wall",
            Edit::TakeoffZone(_) => "takeoff_zone",
            Edit::Vehicles(_) => "vehicles",
            Edit::Presets(_) => "presets",
            Edit::Bricks(_) => "bricks",
            Edit::Name(_) => "name",
            Edit::Seed(_) => "seed",
            Edit::Rules(_) => "rules",
            Edit::Strategy(_) => "strategy",
            _ => return None,
        })
    }

    /// Applies the edit; on error the mission is unchanged.
    pub fn apply(&self, m: &mut Mission) -> Result<(), EditError> {
        match self {
            Edit::SetBrick { at, index, colour } => {
                let bricks = existing_layer(m, *at)?;
                let len = bricks.len();
                *bricks.get_mut(*index).ok_or(EditError::NoSuchBrick {
                    at: *at,
                    index: *index,
                    len,
                })? = *colour;
            }
            Edit::InsertBrick { at, index, colour } => {
                let bricks = layer_or_new(&mut m.pattern, *at);
                if *index > bricks.len() {
                    let len = bricks.len();
                    return Err(EditError::BadInsert {
                        at: *at,
                        index: *index,
                        len,
                    });
                }
                bricks.insert(*index, *colour);
            }
            Edit::DeleteBrick { at, index } => {
                let bricks = existing_layer(m, *at)?;
                if *index >= bricks.len() {
                    let len = bricks.len();
                    return Err(EditError::NoSuchBrick {
                        at: *at,
                        index: *index,
                        len,
                    });
                }
                bricks.remove(*index);
                if bricks.is_empty() {
                    // An empty line cannot be written in the official format.
                    m.pattern
                        .lines
                        .retain(|l| (l.wall, l.run, l.layer) != (at.wall, at.run, at.layer));
                }
            }
            Edit::MoveBrick { at, from, to } => {
                let bricks = existing_layer(m, *at)?;
                let len = bricks.len();
                for i in [from, to] {
                    if *i >= len {
                        return Err(EditError::NoSuchBrick {
                            at: *at,
                            index: *i,
                            len,
                        });
                    }
                }
                let brick = bricks.remove(*from);
                bricks.insert(*to, brick);
            }
            Edit::CopyLayer { from, to } => {
                let source = m
                    .pattern
                    .layer(from.wall, from.run, from.layer)
                    .ok_or(EditError::NoSuchLayer(*from))?
                    .to_vec();
                *layer_or_new(&mut m.pattern, *to) = source;
            }
            Edit::RandomLayer { at, seed } => {
                let spec = m.pattern_spec();
                let bricks = spec
                    .walls
                    .iter()
                    .find(|w| w.wall == at.wall)
                    .map(|w| w.random_layer(*seed, at.run, at.layer))
                    .unwrap_or_default();
                *layer_or_new(&mut m.pattern, *at) = bricks;
            }
            Edit::Pattern(p) => m.pattern = p.clone(),
            Edit::UavPile(p) => m.uav_pile = p.clone(),
            Edit::UgvPile(p) => m.ugv_pile = p.clone(),
            Edit::Corridors(c) => m.corridors = c.clone(),
            Edit::UavWall(w) => m.uav_wall = w.clone(),
            Edit::UgvWall(w) => m.ugv_wall = w.clone(),
            Edit::TakeoffZone(z) => m.arena.takeoff_zone = z.clone(),
            Edit::Vehicles(v) => m.vehicles = v.clone(),
            Edit::Presets(p) => m.presets = p.clone(),
            Edit::Bricks(b) => m.bricks = b.clone(),
            Edit::Name(n) => m.name = n.clone(),
            Edit::Seed(s) => m.seed = *s,
            Edit::Rules(r) => m.rules = r.clone(),
            Edit::Strategy(s) => m.strategy = s.clone(),
        }
        Ok(())
    }
}

fn existing_layer(m: &mut Mission, at: LayerRef) -> Result<&mut Vec<Colour>, EditError> {
    m.pattern
        .lines
        .iter_mut()
        .find(|l| (l.wall, l.run, l.layer) == (at.wall, at.run, at.layer))
        .map(|l| &mut l.bricks)
        .ok_or(EditError::NoSuchLayer(at))
}

/// The layer's bricks, creating the line where the official order puts it (by wall, then layer,
/// then run) when the pattern lacks it.
fn layer_or_new(pattern: &mut Pattern, at: LayerRef) -> &mut Vec<Colour> {
    let key = |l: &PatternLine| (l.wall, l.layer, l.run);
    let index = match pattern
        .lines
        .iter()
        .position(|l| (l.wall, l.run, l.layer) == (at.wall, at.run, at.layer))
    {
        Some(i) => i,
        None => {
            let want = (at.wall, at.layer, at.run);
            let i = pattern
                .lines
                .iter()
                .position(|l| key(l) > want)
                .unwrap_or(pattern.lines.len());
            pattern.lines.insert(
                i,
                PatternLine {
                    wall: at.wall,
                    run: at.run,
                    layer: at.layer,
                    bricks: Vec::new(),
                },
            );
            i
        }
    };
    &mut pattern.lines[index].bricks
}

/// One undo step: what it did and the mission before and after it.
#[derive(Debug, Clone)]
struct Step {
    label: String,
    key: Option<&'static str>,
    before: Mission,
    after: Mission,
}

/// A mission being edited: its undo and redo history, the last saved state, and the
/// diagnostics of the mission as it is now.
#[derive(Debug, Clone)]
pub struct Document {
    mission: Mission,
    /// What was last saved or opened; `None` for a mission not saved anywhere yet.
    saved: Option<Mission>,
    undo: Vec<Step>,
    redo: Vec<Step>,
    /// The last step may still take edits of the same key (a drag in progress).
    open: bool,
    diagnostics: Vec<Diagnostic>,
    /// Counts every change to the mission, undo and redo included.
    revision: u64,
}

impl Document {
    /// A document on `mission`, taken as saved.
    pub fn new(mission: Mission) -> Document {
        Document {
            diagnostics: validate::validate(&mission),
            saved: Some(mission.clone()),
            mission,
            undo: Vec::new(),
            redo: Vec::new(),
            open: false,
            revision: 0,
        }
    }

    /// A document on a mission that has no file yet: unsaved until it is saved.
    pub fn unsaved(mission: Mission) -> Document {
        Document {
            saved: None,
            ..Document::new(mission)
        }
    }

    pub fn mission(&self) -> &Mission {
        &self.mission
    }

    /// The diagnostics of the mission as it is now.
    pub fn diagnostics(&self) -> &[Diagnostic] {
        &self.diagnostics
    }

    /// True when the mission has errors, which block running it.
    pub fn has_errors(&self) -> bool {
        validate::has_errors(&self.diagnostics)
    }

    /// The diagnostics whose field is `prefix` or lies under it (`uav_pile` takes
    /// `uav_pile.rows`).
    pub fn diagnostics_at<'a>(&'a self, prefix: &'a str) -> impl Iterator<Item = &'a Diagnostic> + 'a {
        self.diagnostics.iter().filter(move |d| {
            d.field == prefix
                || d.field
                    .strip_prefix(prefix)
                    .is_some_and(|rest| rest.starts_with('.') || rest.starts_with('['))
        })
    }

    /// The diagnostics of one pattern line.
    pub fn diagnostics_of_layer(&self, at: LayerRef) -> impl Iterator<Item = &Diagnostic> + '_ {
        let index = self.mission.pattern.line_index(at.wall, at.run, at.layer);
        self.diagnostics
            .iter()
            .filter(move |d| index.is_some() && d.pattern_line == index)
    }

    /// Differs from what was last saved (or opened).
    pub fn dirty(&self) -> bool {
        self.saved.as_ref() != Some(&self.mission)
    }

    /// Counts changes, so views know when to rebuild.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Takes the mission as it is now as saved.
    pub fn mark_saved(&mut self) {
        self.saved = Some(self.mission.clone());
    }

    /// Applies an edit as one undo step. With `gesture`, it merges into the previous step when
    /// that was the same kind of edit in the same gesture, so a drag undoes in one go; call
    /// [`Document::end_gesture`] when the gesture ends. An edit that changes nothing is dropped.
    pub fn apply(&mut self, edit: Edit, gesture: bool) -> Result<(), EditError> {
        let mut after = self.mission.clone();
        edit.apply(&mut after)?;
        if after == self.mission {
            return Ok(());
        }
        let key = edit.merge_key();
        let merge = gesture && self.open && key.is_some() && self.undo.last().is_some_and(|s| s.key == key);
        if merge && let Some(last) = self.undo.last_mut() {
            last.after = after.clone();
        } else {
            let before = std::mem::replace(&mut self.mission, after.clone());
            self.undo.push(Step {
                label: edit.label(),
                key,
                before,
                after: after.clone(),
            });
            if self.undo.len() > UNDO_DEPTH {
                self.undo.remove(0);
            }
        }
        self.mission = after;
        self.open = gesture;
        self.redo.clear();
        self.changed();
        Ok(())
    }

    /// Closes the current gesture: the next edit is a step of its own.
    pub fn end_gesture(&mut self) {
        self.open = false;
    }

    /// What undo would take back.
    pub fn undo_label(&self) -> Option<&str> {
        self.undo.last().map(|s| s.label.as_str())
    }

    pub fn redo_label(&self) -> Option<&str> {
        self.redo.last().map(|s| s.label.as_str())
    }

    /// Takes back the last step; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(step) = self.undo.pop() else {
            return false;
        };
        self.mission = step.before.clone();
        self.redo.push(step);
        self.open = false;
        self.changed();
        true
    }

    /// Does again the last step undone; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(step) = self.redo.pop() else {
            return false;
        };
        self.mission = step.after.clone();
        self.undo.push(step);
        self.open = false;
        self.changed();
        true
    }

    fn changed(&mut self) {
        self.revision += 1;
        self.diagnostics = validate::validate(&self.mission);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn at(run: u32, layer: u32) -> LayerRef {
        LayerRef {
            wall: WallKind::Uav,
            run,
            layer,
        }
    }

    fn layer(d: &Document, a: LayerRef) -> Vec<Colour> {
        d.mission()
            .pattern
            .layer(a.wall, a.run, a.layer)
            .unwrap()
            .to_vec()
    }

    #[test]
    fn a_bad_colour_is_diagnosed_at_its_line_and_undo_takes_it_away() {
        let mut d = Document::new(Mission::default());
        assert!(!d.has_errors() && !d.dirty());
        let a = at(1, 1);
        let first = layer(&d, a)[0];
        let other = if first == Colour::Red {
            Colour::Blue
        } else {
            Colour::Red
        };
        d.apply(
            Edit::SetBrick {
                at: a,
                index: 0,
                colour: other,
            },
            false,
        )
        .unwrap();
        assert!(d.dirty());
        let found: Vec<_> = d.diagnostics_of_layer(a).map(|x| x.code).collect();
        assert!(found.contains(&"layer-colours"), "{found:?}");
        assert!(
            d.diagnostics_of_layer(at(2, 1)).next().is_none(),
            "only at its own line"
        );
        assert_eq!(
            d.undo_label(),
            Some(format!("set {a}, brick 1 to {}", other.pattern_word()).as_str())
        );
        assert!(d.undo());
        assert!(!d.has_errors() && !d.dirty());
        assert_eq!(layer(&d, a)[0], first);
        assert!(d.redo());
        assert!(d.has_errors());
        assert!(!d.redo(), "nothing more to redo");
    }

    #[test]
    fn insert_move_and_delete_keep_the_layer_in_order() {
        let mut d = Document::new(Mission::default());
        let a = at(2, 1);
        let start = layer(&d, a);
        d.apply(
            Edit::InsertBrick {
                at: a,
                index: 7,
                colour: Colour::Blue,
            },
            false,
        )
        .unwrap();
        assert_eq!(layer(&d, a).len(), 8);
        let codes: Vec<_> = d.diagnostics_of_layer(a).map(|x| x.code).collect();
        assert!(
            codes.contains(&"layer-colours") && codes.contains(&"layer-overflow"),
            "{codes:?}"
        );
        d.apply(Edit::DeleteBrick { at: a, index: 7 }, false).unwrap();
        assert_eq!(layer(&d, a), start);
        d.apply(
            Edit::MoveBrick {
                at: a,
                from: 0,
                to: 6,
            },
            false,
        )
        .unwrap();
        let moved = layer(&d, a);
        assert_eq!(moved[6], start[0]);
        assert_eq!(&moved[..6], &start[1..]);
        assert!(!d.has_errors(), "a reordered layer is still valid");
        for _ in 0..3 {
            d.undo();
        }
        assert_eq!(layer(&d, a), start);
        assert!(!d.dirty());
    }

    #[test]
    fn edits_outside_the_layer_are_refused_and_change_nothing() {
        let mut d = Document::new(Mission::default());
        let before = d.mission().clone();
        let a = at(1, 1);
        let e = d.apply(Edit::DeleteBrick { at: a, index: 9 }, false).unwrap_err();
        assert_eq!(e.to_string(), "Channel 1, Layer 1 has no brick 10 (it has 7)");
        let e = d.apply(
            Edit::SetBrick {
                at: at(9, 9),
                index: 0,
                colour: Colour::Red,
            },
            false,
        );
        assert_eq!(e.unwrap_err(), EditError::NoSuchLayer(at(9, 9)));
        assert!(
            d.apply(
                Edit::MoveBrick {
                    at: a,
                    from: 0,
                    to: 7
                },
                false
            )
            .is_err()
        );
        assert_eq!(d.mission(), &before);
        assert_eq!(d.undo_label(), None);
    }

    #[test]
    fn deleting_a_whole_layer_then_inserting_brings_its_line_back_in_place() {
        let mut d = Document::new(Mission::default());
        let a = at(4, 2); // the orange channel: two bricks
        let index = d.mission().pattern.line_index(a.wall, a.run, a.layer).unwrap();
        d.apply(Edit::DeleteBrick { at: a, index: 0 }, false).unwrap();
        d.apply(Edit::DeleteBrick { at: a, index: 0 }, false).unwrap();
        assert_eq!(d.mission().pattern.line_index(a.wall, a.run, a.layer), None);
        assert!(d.diagnostics().iter().any(|x| x.code == "pattern-missing-line"));
        for _ in 0..2 {
            d.apply(
                Edit::InsertBrick {
                    at: a,
                    index: 0,
                    colour: Colour::Orange,
                },
                false,
            )
            .unwrap();
        }
        assert_eq!(
            d.mission().pattern.line_index(a.wall, a.run, a.layer),
            Some(index)
        );
        assert!(!d.dirty(), "the same pattern as saved");
    }

    #[test]
    fn copy_and_random_layers() {
        let mut d = Document::new(Mission::default());
        let (a, b) = (at(1, 1), at(2, 2));
        d.apply(Edit::CopyLayer { from: a, to: b }, false).unwrap();
        assert_eq!(layer(&d, a), layer(&d, b));
        d.apply(Edit::RandomLayer { at: b, seed: 11 }, false).unwrap();
        let drawn = layer(&d, b);
        let mut again = Document::new(Mission::default());
        again.apply(Edit::RandomLayer { at: b, seed: 11 }, false).unwrap();
        assert_eq!(layer(&again, b), drawn, "seeded");
        assert!(!d.has_errors());
    }

    #[test]
    fn a_drag_is_one_undo_step_and_a_new_gesture_is_another() {
        let mut d = Document::new(Mission::default());
        let start = d.mission().uav_pile.centre_m;
        for k in 1..=10 {
            let mut pile = d.mission().uav_pile.clone();
            pile.centre_m = start + DVec2::new(0.1 * f64::from(k), 0.0);
            d.apply(Edit::UavPile(pile), true).unwrap();
        }
        d.end_gesture();
        let mut pile = d.mission().uav_pile.clone();
        pile.yaw_deg = 10.0;
        d.apply(Edit::UavPile(pile), true).unwrap();
        d.end_gesture();
        assert!(d.undo());
        assert_eq!(d.mission().uav_pile.yaw_deg, 0.0);
        assert!((d.mission().uav_pile.centre_m.x - start.x - 1.0).abs() < 1e-9);
        assert!(d.undo());
        assert_eq!(d.mission().uav_pile.centre_m, start);
        assert!(!d.undo());
    }

    #[test]
    fn a_new_edit_clears_redo_and_a_no_op_is_not_a_step() {
        let mut d = Document::new(Mission::default());
        d.apply(Edit::Seed(5), false).unwrap();
        d.undo();
        assert!(d.redo_label().is_some());
        d.apply(Edit::Name("x".into()), false).unwrap();
        assert!(d.redo_label().is_none());
        let revision = d.revision();
        d.apply(Edit::Name("x".into()), false).unwrap();
        assert_eq!(d.revision(), revision);
        d.undo();
        assert!(d.undo_label().is_none());
    }

    #[test]
    fn diagnostics_at_a_section_and_the_corridor_by_colour() {
        let mut d = Document::new(Mission::default());
        let mut pile = d.mission().uav_pile.clone();
        pile.rows[0].count = 1;
        d.apply(Edit::UavPile(pile), false).unwrap();
        assert!(d.diagnostics_at("uav_pile").any(|x| x.code == "pile-short"));
        assert_eq!(
            d.diagnostics_at("uav").count(),
            0,
            "a prefix is a whole field name"
        );
        let mut corridors = d.mission().corridors.clone();
        corridors.by_colour.insert(Colour::Blue, 4.0);
        d.apply(Edit::Corridors(corridors), false).unwrap();
        let at_blue: Vec<_> = d.diagnostics_at("corridors").map(|x| x.field.as_str()).collect();
        assert_eq!(at_blue, ["corridors.by_colour.blue"]);
    }

    #[test]
    fn a_brick_made_too_heavy_is_diagnosed_at_its_mass() {
        let mut d = Document::new(Mission::default());
        let mut bricks = d.mission().bricks.clone();
        bricks.orange.mass_kg = 12.0;
        d.apply(Edit::Bricks(bricks), false).unwrap();
        let at: Vec<_> = d
            .diagnostics_at("bricks")
            .map(|x| (x.code, x.field.as_str()))
            .collect();
        assert!(
            at.contains(&("brick-too-heavy", "bricks.orange.mass_kg")),
            "{at:?}"
        );
        assert!(d.has_errors());
        d.undo();
        assert!(!d.has_errors());
    }

    #[test]
    fn a_mission_without_a_file_is_unsaved_until_saved() {
        let mut d = Document::unsaved(Mission::default());
        assert!(d.dirty());
        d.mark_saved();
        assert!(!d.dirty());
    }

    #[test]
    fn saving_clears_dirty_and_undoing_past_it_sets_it_again() {
        let mut d = Document::new(Mission::default());
        d.apply(Edit::Seed(5), false).unwrap();
        d.mark_saved();
        assert!(!d.dirty());
        d.undo();
        assert!(d.dirty());
        d.redo();
        assert!(!d.dirty());
    }
}
