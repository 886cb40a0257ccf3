//! Altitude corridors: heavier bricks fly lower (the seed's weight rule) unless the mission gives
//! a colour its own corridor, unladen flights follow
//! the mission's rule, and two legs that cross in plan never share a corridor when another one is
//! free, so crossing agents stay at least the corridor spacing apart vertically.

use glam::DVec2;

use crate::colour::Colour;
use crate::geometry::segment_distance;
use crate::mission::{BrickTypes, Corridors, UnladenRule};

/// A transit leg in plan, with the corridor it flies in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    pub from_m: DVec2,
    pub to_m: DVec2,
    pub altitude_m: f64,
}

/// The corridor an agent prefers for a leg carrying `payload` (or nothing).
pub fn preferred(corridors: &Corridors, bricks: &BrickTypes, payload: Option<Colour>) -> f64 {
    let alts = sorted(corridors);
    let Some(&highest) = alts.last() else {
        return 0.0;
    };
    match payload {
        None => match corridors.unladen {
            UnladenRule::Highest => highest,
            UnladenRule::Lowest => alts[0],
        },
        Some(colour) if corridors.by_colour.contains_key(&colour) => corridors.by_colour[&colour],
        Some(colour) => {
            // Rank of this brick's mass among the distinct masses, heaviest first.
            let mut masses: Vec<f64> = Colour::ALL.iter().map(|c| bricks.get(*c).mass_kg).collect();
            masses.sort_by(|a, b| b.total_cmp(a));
            masses.dedup();
            let mass = bricks.get(colour).mass_kg;
            let rank = masses.iter().position(|m| *m == mass).unwrap_or(0);
            alts[rank.min(alts.len() - 1)]
        }
    }
}

/// Picks the corridor for `from -> to`: the preferred one unless a leg already flying crosses
/// it there, then the nearest free one (lower first for a laden leg, higher first unladen).
/// Returns the preferred corridor when all are taken; the separation supervisor then resolves it.
pub fn assign(
    corridors: &Corridors,
    bricks: &BrickTypes,
    payload: Option<Colour>,
    from_m: DVec2,
    to_m: DVec2,
    others: &[Leg],
) -> f64 {
    let alts = sorted(corridors);
    let want = preferred(corridors, bricks, payload);
    let crossing: Vec<&Leg> = others
        .iter()
        .filter(|l| segment_distance(from_m, to_m, l.from_m, l.to_m) < corridors.crossing_clearance_m)
        .collect();
    let free = |alt: f64| {
        crossing
            .iter()
            .all(|l| (l.altitude_m - alt).abs() >= corridors.min_vertical_separation_m - 1e-9)
    };
    let mut order: Vec<f64> = alts.clone();
    order.sort_by(|a, b| {
        let (da, db) = ((a - want).abs(), (b - want).abs());
        da.total_cmp(&db).then(if payload.is_some() {
            a.total_cmp(b)
        } else {
            b.total_cmp(a)
        })
    });
    order.into_iter().find(|a| free(*a)).unwrap_or(want)
}

fn sorted(corridors: &Corridors) -> Vec<f64> {
    let mut alts = corridors.altitudes_m.clone();
    alts.sort_by(f64::total_cmp);
    alts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup() -> (Corridors, BrickTypes) {
        (Corridors::default(), BrickTypes::default())
    }

    /// The default corridors, lowest first.
    fn levels(c: &Corridors) -> (f64, f64, f64) {
        match sorted(c)[..] {
            [low, mid, high] => (low, mid, high),
            _ => panic!("three corridors: {:?}", c.altitudes_m),
        }
    }

    #[test]
    fn a_colour_given_its_own_corridor_flies_there() {
        let (mut c, b) = setup();
        let (low, _, high) = levels(&c);
        c.by_colour.insert(Colour::Red, low);
        assert_eq!(preferred(&c, &b, Some(Colour::Red)), low);
        assert_eq!(
            preferred(&c, &b, Some(Colour::Green)),
            high,
            "the others keep the weight rule"
        );
    }

    #[test]
    fn heavier_bricks_fly_lower() {
        let (c, b) = setup();
        let (low, mid, high) = levels(&c);
        assert_eq!(preferred(&c, &b, Some(Colour::Orange)), low);
        assert_eq!(preferred(&c, &b, Some(Colour::Blue)), mid);
        assert_eq!(preferred(&c, &b, Some(Colour::Red)), high);
        assert_eq!(preferred(&c, &b, Some(Colour::Green)), high);
        assert_eq!(preferred(&c, &b, None), high);
        let lowest = Corridors {
            unladen: UnladenRule::Lowest,
            ..c
        };
        assert_eq!(preferred(&lowest, &b, None), low);
    }

    #[test]
    fn crossing_legs_get_corridors_apart() {
        let (c, b) = setup();
        let a = DVec2::new(0.0, 0.0);
        let z = DVec2::new(20.0, 20.0);
        let first = assign(&c, &b, Some(Colour::Red), a, z, &[]);
        let legs = [Leg {
            from_m: a,
            to_m: z,
            altitude_m: first,
        }];
        // A red leg crossing the first one moves out of the highest corridor.
        let second = assign(
            &c,
            &b,
            Some(Colour::Red),
            DVec2::new(0.0, 20.0),
            DVec2::new(20.0, 0.0),
            &legs,
        );
        let apart = c.min_vertical_separation_m;
        assert!((second - first).abs() >= apart, "{first} {second}");
        let legs = [
            legs[0],
            Leg {
                from_m: DVec2::new(0.0, 20.0),
                to_m: DVec2::new(20.0, 0.0),
                altitude_m: second,
            },
        ];
        let third = assign(&c, &b, None, DVec2::new(10.0, 0.0), DVec2::new(10.0, 20.0), &legs);
        for l in &legs {
            assert!((third - l.altitude_m).abs() >= apart);
        }
    }

    #[test]
    fn legs_far_apart_keep_their_preference() {
        let (c, b) = setup();
        let (_, _, high) = levels(&c);
        let legs = [Leg {
            from_m: DVec2::ZERO,
            to_m: DVec2::new(5.0, 0.0),
            altitude_m: high,
        }];
        let alt = assign(
            &c,
            &b,
            Some(Colour::Red),
            DVec2::new(0.0, 30.0),
            DVec2::new(5.0, 30.0),
            &legs,
        );
        assert_eq!(alt, high);
    }
}
