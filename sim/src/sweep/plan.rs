//! What a sweep runs: its seeds (`1..64`, `1,5,9`, `1..16,2020`), its variants (the cross
//! product of missions, patterns and `--set KEY=V1,V2` lists), the trial list in a fixed order,
//! the deterministic slices a cluster's array job takes, and the sweep's id, a hash of all of it.

use mason_planner::Mission;
use mason_planner::mission::{Override, OverrideError};

/// Parses a seed list: comma-separated seeds and inclusive ranges `A..B`, in order, each seed
/// once. Empty, malformed or reversed lists are errors that quote what was given.
pub fn parse_seeds(given: &str) -> Result<Vec<u64>, String> {
    let bad =
        |why: &str| format!("--seeds {given:?}: {why}; expected seeds and ranges, e.g. 1..64 or 1..16,2020");
    let mut seeds = Vec::new();
    for part in given.split(',').map(str::trim) {
        if part.is_empty() {
            return Err(bad("an empty item"));
        }
        let (from, to) = match part.split_once("..") {
            Some((a, b)) => (a.trim(), b.trim().trim_start_matches('=')),
            None => (part, part),
        };
        let from: u64 = from
            .parse()
            .map_err(|_| bad(&format!("{from:?} is not a seed")))?;
        let to: u64 = to.parse().map_err(|_| bad(&format!("{to:?} is not a seed")))?;
        if to < from {
            return Err(bad(&format!("the range {part} runs backwards")));
        }
        for seed in from..=to {
            if !seeds.contains(&seed) {
                seeds.push(seed);
            }
        }
    }
    Ok(seeds)
}

/// One `--set KEY=V1,V2,...`: the values one field takes in turn. Commas inside brackets,
/// braces or quotes belong to the value (`corridors.altitudes_m=[3,5.5,8],[3,5,7]` is two).
pub fn parse_set_list(given: &str) -> Result<Vec<Override>, OverrideError> {
    let Some((key, values)) = given.split_once('=') else {
        return Err(OverrideError {
            given: given.to_string(),
            message: "expected KEY=VALUE or KEY=V1,V2,..., e.g. planner.ugv_trip_load=2,3,4".into(),
        });
    };
    split_top_level(values)
        .into_iter()
        .map(|v| format!("{key}={v}").parse())
        .collect()
}

/// `text` split at the commas outside brackets, braces and double quotes.
fn split_top_level(text: &str) -> Vec<&str> {
    let mut parts = Vec::new();
    let (mut depth, mut quoted, mut start) = (0_i32, false, 0);
    for (i, c) in text.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                parts.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&text[start..]);
    parts
}

/// One variant of a sweep: a label that says what sets it apart, and its mission.
#[derive(Debug, Clone)]
pub struct Variant {
    pub label: String,
    pub mission: Mission,
}

/// A mission as the sweep was given it: the name its label uses and the mission.
#[derive(Debug, Clone)]
pub struct NamedMission {
    pub name: String,
    pub mission: Mission,
}

/// The cross product of the missions (each with its pattern already chosen) and every value of
/// every set list, in order: missions outermost, the last list innermost. Each override is
/// applied and the result must still be a mission; the caller validates it.
pub fn variants(
    missions: &[NamedMission],
    set_lists: &[Vec<Override>],
) -> Result<Vec<Variant>, OverrideError> {
    let mut combos: Vec<Vec<&Override>> = vec![Vec::new()];
    for list in set_lists {
        combos = combos
            .iter()
            .flat_map(|c| {
                list.iter().map(move |o| {
                    let mut next = c.clone();
                    next.push(o);
                    next
                })
            })
            .collect();
    }
    let mut out = Vec::new();
    for m in missions {
        for combo in &combos {
            let overrides: Vec<Override> = combo.iter().map(|o| (*o).clone()).collect();
            let mut parts: Vec<String> = Vec::new();
            if missions.len() > 1 {
                parts.push(m.name.clone());
            }
            parts.extend(overrides.iter().map(ToString::to_string));
            out.push(Variant {
                label: if parts.is_empty() {
                    "as given".to_string()
                } else {
                    parts.join(" ")
                },
                mission: m.mission.with_overrides(&overrides)?,
            });
        }
    }
    Ok(out)
}

/// One trial of a sweep: which variant, which seed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct TrialKey {
    pub variant: usize,
    pub seed: u64,
}

impl TrialKey {
    /// The file stem of its report: `v0-seed17`.
    pub fn stem(&self) -> String {
        format!("v{}-seed{}", self.variant, self.seed)
    }
}

/// Every trial, variant by variant, seed by seed, in the order given.
pub fn trial_list(variant_count: usize, seeds: &[u64]) -> Vec<TrialKey> {
    (0..variant_count)
        .flat_map(|variant| seeds.iter().map(move |&seed| TrialKey { variant, seed }))
        .collect()
}

/// A slice of the trial list: shard `index` (1-based) of `count`, every count-th trial from
/// the index-th, so shards are balanced across variants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s:?}: expected I/N with 1 <= I <= N, e.g. 2/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        Shard::new(index, count).ok_or_else(bad)
    }
}

impl Shard {
    pub fn new(index: usize, count: usize) -> Option<Shard> {
        (count >= 1 && (1..=count).contains(&index)).then_some(Shard { index, count })
    }

    pub fn take(&self, trials: &[TrialKey]) -> Vec<TrialKey> {
        trials
            .iter()
            .enumerate()
            .filter(|(i, _)| i % self.count == self.index - 1)
            .map(|(_, t)| *t)
            .collect()
    }
}

/// A stable 64-bit FNV-1a hash of `text`, as a sweep's id: the same parameters always give the
/// same id, on any machine and build.
pub fn stable_id(text: &str) -> String {
    stable_id_of_bytes(text.as_bytes())
}

/// [`stable_id`] of any bytes (a build of `mason`, say).
pub fn stable_id_of_bytes(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_read_as_lists_and_inclusive_ranges() {
        assert_eq!(parse_seeds("1..4").unwrap(), vec![1, 2, 3, 4]);
        assert_eq!(parse_seeds("1..3,2020, 2").unwrap(), vec![1, 2, 3, 2020]);
        assert_eq!(parse_seeds("7").unwrap(), vec![7]);
        for bad in ["", "1..", "a..3", "5..1", "1,,2", "-1"] {
            let e = parse_seeds(bad).unwrap_err();
            assert!(e.starts_with("--seeds"), "{bad}: {e}");
        }
    }

    #[test]
    fn a_set_list_splits_at_top_level_commas_only() {
        let v = parse_set_list("planner.ugv_trip_load=2,3,4").unwrap();
        assert_eq!(v.len(), 3);
        let v = parse_set_list("corridors.altitudes_m=[3,5.5,8],[3,5,7]").unwrap();
        assert_eq!(v.len(), 2);
        assert_eq!(v[1].to_string(), "corridors.altitudes_m=[3, 5, 7]");
        assert!(parse_set_list("no-equals").is_err());
    }

    #[test]
    fn variants_are_the_cross_product_and_unknown_fields_are_refused() {
        let m = NamedMission {
            name: "default".into(),
            mission: Mission::default(),
        };
        let loads = parse_set_list("planner.ugv_trip_load=2,3,4").unwrap();
        let sep = parse_set_list("planner.separation.horizon_secs=3,4").unwrap();
        let v = variants(std::slice::from_ref(&m), &[loads, sep]).unwrap();
        assert_eq!(v.len(), 6);
        assert_eq!(
            v[0].label,
            "planner.ugv_trip_load=2 planner.separation.horizon_secs=3"
        );
        assert_eq!(v[5].mission.planner.ugv_trip_load, 4);
        assert_eq!(v[5].mission.planner.separation.horizon_secs, 4.0);
        let typo = parse_set_list("planner.ugv_trip_lod=2").unwrap();
        assert!(variants(&[m], &[typo]).is_err());
    }

    #[test]
    fn shards_cover_the_trials_once() {
        let trials = trial_list(3, &[1, 2, 3, 4, 5]);
        let mut all: Vec<TrialKey> = (1..=4)
            .flat_map(|i| Shard::new(i, 4).unwrap().take(&trials))
            .collect();
        all.sort();
        let mut expected = trials.clone();
        expected.sort();
        assert_eq!(all, expected);
        assert!("0/4".parse::<Shard>().is_err() && "5/4".parse::<Shard>().is_err());
        assert!("2/4".parse::<Shard>().is_ok());
    }

    #[test]
    fn the_id_is_stable() {
        assert_eq!(stable_id(""), "cbf29ce484222325");
        assert_ne!(stable_id("a"), stable_id("b"));
    }
}
