//! The detectors on synthetic images drawn in palette colours under shading.

use glam::DVec2;
use image::RgbaImage;
use mason_planner::colour::Colour;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::draw::{canvas, fill, moments, rect};
use super::*;
use crate::palette::{self, AMBIENT};
use crate::perception::polygon::normalise_axis_deg;

const W: u32 = 640;
const H: u32 = 480;

fn ground() -> RgbaImage {
    canvas(W, H, palette::GROUND, 0.8)
}

/// A brick of `colour` from above: its plate (`plate` x `plate * 0.75`) centred on a body
/// half as long again and a third as wide again, as the red brick's.
fn brick_from_above(img: &mut RgbaImage, colour: Colour, c: DVec2, plate: f64, angle_deg: f64) -> Vec<DVec2> {
    let (pl, pw) = (plate, plate * 0.75);
    fill(
        img,
        &rect(c, pl * 1.5, pw * 4.0 / 3.0, angle_deg),
        palette::brick(colour),
        0.6,
    );
    let p = rect(c, pl, pw, angle_deg);
    fill(img, &p, palette::PLATE, 0.9);
    p
}

fn axis_error_deg(a: f64, b: f64) -> f64 {
    normalise_axis_deg(a - b).abs()
}

#[derive(Debug, Default)]
struct Errors {
    n: usize,
    /// Detections off by 0.5 degrees or 2 % or more.
    beyond: usize,
    sum: [f64; 3],
    max: [f64; 3],
}

impl Errors {
    fn add(&mut self, e: [f64; 3]) {
        self.n += 1;
        for ((sum, max), e) in self.sum.iter_mut().zip(&mut self.max).zip(e) {
            *sum += e;
            *max = max.max(e);
        }
    }

    fn mean(&self) -> [f64; 3] {
        self.sum.map(|s| s / self.n as f64)
    }
}

/// The area a pixel count can be trusted to: 2 %, or on a small blob with a side along the
/// pixel grid, where a whole row or column of pixel centres falls in or out at once, half a
/// pixel all round.
fn area_tolerance(l: f64, w: f64) -> f64 {
    ((l + w) / (2.0 * l * w)).max(0.02)
}

/// The yaw a pixel blob can be trusted to: 0.5 degrees, or what quantisation allows on a
/// near-square blob. A long side tilted slightly off the pixel grid is drawn as one column step,
/// which misplaces slivers up to a pixel wide along it and shifts mu11 by up to about L / 12
/// px^2; the axis turns by that over the variance gap (L^2 - W^2) / 12.
fn yaw_tolerance_deg(l: f64, w: f64) -> f64 {
    (l / (l * l - w * w)).to_degrees().max(0.5)
}

#[test]
fn pick_measures_rotated_plates_on_red_bricks_under_any_shade() {
    let mut rng = ChaCha8Rng::seed_from_u64(2020);
    // The plates of the red, green and blue, and orange bricks.
    let aspects = [0.20 / 0.15, 0.30 / 0.15, 0.19 / 0.15];
    let (mut small, mut large) = (Errors::default(), Errors::default());
    for _ in 0..300 {
        let area = (rng.random_range(500f64.ln()..20000f64.ln())).exp();
        let aspect = aspects[rng.random_range(0..aspects.len())];
        let (l, w) = ((area * aspect).sqrt(), (area / aspect).sqrt());
        let angle = rng.random_range(-180.0..180.0);
        let reach = (l * 1.5).hypot(w * 4.0 / 3.0) / 2.0 + 2.0;
        let c = DVec2::new(
            rng.random_range(reach..f64::from(W) - reach),
            rng.random_range(reach..f64::from(H) - reach),
        );
        let mut img = canvas(W, H, palette::GROUND, rng.random_range(AMBIENT..1.0));
        let body = rect(c, l * 1.5, w * 4.0 / 3.0, angle);
        fill(
            &mut img,
            &body,
            palette::brick(Colour::Red),
            rng.random_range(AMBIENT..1.0),
        );
        let plate = rect(c, l, w, angle);
        fill(&mut img, &plate, palette::PLATE, rng.random_range(0.7..1.0));
        let truth = moments(&plate);
        let bin = if area < 5000.0 { &mut small } else { &mut large };
        for colour in [None, Some(Colour::Red)] {
            let b = detect_pick(&img, colour).expect("the plate is seen");
            let e = [
                b.centre_px.distance(truth.centroid),
                axis_error_deg(b.yaw_deg, angle),
                (b.area_px / truth.area - 1.0).abs(),
            ];
            let yaw_tol = yaw_tolerance_deg(l, w);
            let pose = format!("area {area:.0} aspect {aspect:.2} angle {angle:.1}");
            assert!(
                e[0] < 0.5 && e[1] < yaw_tol && e[2] < area_tolerance(l, w),
                "{pose}: {e:?}"
            );
            bin.add(e);
            bin.beyond += usize::from(e[1] >= 0.5 || e[2] >= 0.02);
        }
        assert!(detect_pick(&img, Some(Colour::Blue)).is_none());
    }
    for (name, e) in [("500-5000 px", &small), ("5000-20000 px", &large)] {
        let (m, x) = (e.mean(), e.max);
        eprintln!(
            "pick, {name}, {} detections: centre mean {:.3} max {:.3} px, yaw mean {:.3} max {:.3} deg, \
             area mean {:.2} max {:.2} %, {} beyond 0.5 deg or 2 %",
            e.n,
            m[0],
            x[0],
            m[1],
            x[1],
            m[2] * 100.0,
            x[2] * 100.0,
            e.beyond
        );
        assert!(m[1] < 0.5, "{name}: mean yaw error {}", m[1]);
    }
}

#[test]
fn the_colour_filter_picks_the_blue_plate_over_a_nearer_red_one() {
    let mut img = ground();
    let red = brick_from_above(&mut img, Colour::Red, DVec2::new(330.0, 250.0), 50.0, 10.0);
    let blue = brick_from_above(&mut img, Colour::Blue, DVec2::new(120.0, 100.0), 50.0, -30.0);
    let at = |c: Option<Colour>| detect_pick(&img, c).map(|b| b.centre_px);
    assert!(
        at(Some(Colour::Blue))
            .expect("blue")
            .distance(moments(&blue).centroid)
            < 0.5
    );
    assert!(
        at(Some(Colour::Red))
            .expect("red")
            .distance(moments(&red).centroid)
            < 0.5
    );
    assert!(at(None).expect("any").distance(moments(&red).centroid) < 0.5);
    assert_eq!(at(Some(Colour::Green)), None);
}

#[test]
fn pick_takes_the_plate_nearest_the_centre_among_the_large_ones() {
    let mut img = ground();
    let big = brick_from_above(&mut img, Colour::Green, DVec2::new(120.3, 100.2), 60.0, 0.0);
    let near = brick_from_above(&mut img, Colour::Green, DVec2::new(340.3, 250.2), 45.0, 0.0);
    let found = detect_pick(&img, None).expect("a plate");
    assert!(
        found.centre_px.distance(moments(&near).centroid) < 0.5,
        "{found:?}"
    );
    // Under half the largest's area, the near one no longer counts.
    let mut img = ground();
    brick_from_above(&mut img, Colour::Green, DVec2::new(120.3, 100.2), 60.0, 0.0);
    brick_from_above(&mut img, Colour::Green, DVec2::new(340.3, 250.2), 40.0, 0.0);
    let found = detect_pick(&img, None).expect("a plate");
    assert!(found.centre_px.distance(moments(&big).centroid) < 0.5);
    assert!(!found.contour.is_empty());
}

#[test]
fn an_axis_aligned_plate_has_yaw_zero_and_a_vertical_one_ninety() {
    for (angle, yaw) in [(0.0, 0.0), (90.0, 90.0), (-90.0, 90.0), (180.0, 0.0)] {
        let mut img = ground();
        brick_from_above(&mut img, Colour::Orange, DVec2::new(320.0, 240.0), 80.0, angle);
        assert_eq!(detect_pick(&img, None).expect("a plate").yaw_deg, yaw, "{angle}");
    }
}

#[test]
fn the_contour_runs_round_the_plate() {
    let mut img = ground();
    let plate = brick_from_above(&mut img, Colour::Red, DVec2::new(200.0, 150.0), 60.0, 30.0);
    let b = detect_pick(&img, None).expect("a plate");
    let m = moments(&plate);
    let r_max = 30.0f64.hypot(22.5) + 1.0;
    assert!(b.contour.len() > 100);
    for [x, y] in &b.contour {
        let p = DVec2::new(f64::from(*x) + 0.5, f64::from(*y) + 0.5);
        assert!(p.distance(m.centroid) < r_max, "{p}");
    }
}

/// A brick of `colour` seen from the front and above: its front face and its top face, and a
/// plate on the top running to the top face's far edge (a notch in the colour's outline).
fn brick_from_the_front(img: &mut RgbaImage, colour: Colour, dx: f64) -> Vec<DVec2> {
    let at = |x: f64, y: f64| DVec2::new(x + dx, y);
    let body = palette::brick(colour);
    fill(
        img,
        &[
            at(100.0, 250.0),
            at(300.0, 250.0),
            at(300.0, 330.0),
            at(100.0, 330.0),
        ],
        body,
        0.5,
    );
    fill(
        img,
        &[
            at(120.0, 200.0),
            at(280.0, 200.0),
            at(300.0, 250.0),
            at(100.0, 250.0),
        ],
        body,
        0.95,
    );
    fill(
        img,
        &[
            at(150.0, 200.0),
            at(250.0, 200.0),
            at(256.0, 232.0),
            at(144.0, 232.0),
        ],
        palette::PLATE,
        0.9,
    );
    vec![
        at(120.0, 200.0),
        at(280.0, 200.0),
        at(300.0, 250.0),
        at(300.0, 330.0),
        at(100.0, 330.0),
        at(100.0, 250.0),
    ]
}

#[test]
fn front_takes_the_whole_brick_despite_its_plate_notch() {
    let mut img = ground();
    let red = brick_from_the_front(&mut img, Colour::Red, 0.0);
    brick_from_the_front(&mut img, Colour::Blue, 300.0);
    let truth = moments(&red);
    let b = detect_front(&img, Colour::Red).expect("the red brick");
    assert!(
        b.centre_px.distance(truth.centroid) < 0.5,
        "{} vs {}",
        b.centre_px,
        truth.centroid
    );
    assert!((b.area_px / truth.area - 1.0).abs() < 0.01);
    let colour_only = blobs(&colour_mask(&img, Colour::Red), 30);
    assert!(
        colour_only[0].area_px < 0.9 * truth.area,
        "the plate notches the colour"
    );
    assert!(detect_front(&img, Colour::Blue).expect("blue").centre_px.x > 400.0);
    assert!(detect_front(&img, Colour::Green).is_none());
}

#[test]
fn front_ignores_a_lone_plate() {
    let mut img = ground();
    fill(
        &mut img,
        &rect(DVec2::new(320.0, 240.0), 60.0, 40.0, 0.0),
        palette::PLATE,
        1.0,
    );
    assert!(detect_front(&img, Colour::Red).is_none());
}

fn target(class: EdgeClass, end: EdgeEnd, run_deg: f64, near_px: DVec2) -> EdgeTarget {
    EdgeTarget {
        class,
        end,
        run_dir_px: DVec2::from_angle(run_deg.to_radians()),
        near_px,
        band_px: None,
    }
}

#[test]
fn edge_finds_both_ends_of_a_rotated_brick() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut errors = Errors::default();
    for _ in 0..200 {
        let angle: f64 = rng.random_range(-180.0..180.0);
        let (l, w) = (rng.random_range(120.0..360.0), rng.random_range(20.0..50.0));
        let c = DVec2::new(rng.random_range(280.0..360.0), rng.random_range(200.0..280.0));
        let mut img = canvas(W, H, palette::GROUND, rng.random_range(AMBIENT..1.0));
        fill(
            &mut img,
            &rect(c, l, w, angle),
            palette::brick(Colour::Red),
            rng.random_range(AMBIENT..1.0),
        );
        let u = DVec2::from_angle(angle.to_radians());
        let run = angle + rng.random_range(-20.0..20.0);
        for (end, sign) in [(EdgeEnd::End, 1.0), (EdgeEnd::Start, -1.0)] {
            let want = c + u * (sign * l / 2.0);
            let near = want + DVec2::new(rng.random_range(-30.0..30.0), rng.random_range(-30.0..30.0));
            let found =
                detect_edge(&img, target(EdgeClass::Brick(Colour::Red), end, run, near)).expect("an edge");
            let turned = (found.angle_deg - angle + 180.0).rem_euclid(360.0) - 180.0;
            let e = [
                found.point_px.distance(want),
                turned.abs(),
                ((found.point_px - want).dot(u) * sign).abs(),
            ];
            assert!(
                e[0] < 1.0 && e[1] < 1.0,
                "angle {angle:.1} l {l:.0} w {w:.0} {end:?}: {e:?}"
            );
            errors.add(e);
        }
    }
    let (m, x) = (errors.mean(), errors.max);
    eprintln!(
        "edge over {} ends: point mean {:.3} max {:.3} px (along the run mean {:.3} max {:.3}), \
         angle mean {:.3} max {:.3} deg",
        errors.n, m[0], x[0], m[2], x[2], m[1], x[1]
    );
}

#[test]
fn edge_takes_the_brick_nearest_where_the_plan_expects_it() {
    let mut img = ground();
    fill(
        &mut img,
        &rect(DVec2::new(300.0, 150.0), 200.0, 40.0, 0.0),
        palette::brick(Colour::Red),
        0.7,
    );
    fill(
        &mut img,
        &rect(DVec2::new(250.0, 330.0), 240.0, 40.0, 0.0),
        palette::brick(Colour::Red),
        0.7,
    );
    let class = EdgeClass::Brick(Colour::Red);
    let upper = detect_edge(&img, target(class, EdgeEnd::End, 0.0, DVec2::new(420.0, 180.0))).expect("upper");
    assert!(
        upper.point_px.distance(DVec2::new(400.0, 150.0)) < 1.0,
        "{}",
        upper.point_px
    );
    let lower = detect_edge(&img, target(class, EdgeEnd::End, 0.0, DVec2::new(420.0, 300.0))).expect("lower");
    assert!(
        lower.point_px.distance(DVec2::new(370.0, 330.0)) < 1.0,
        "{}",
        lower.point_px
    );
    // Run the other way: the end is on the left and the angle turns round.
    let back = detect_edge(&img, target(class, EdgeEnd::End, 180.0, DVec2::new(100.0, 320.0))).expect("back");
    assert!(back.point_px.distance(DVec2::new(130.0, 330.0)) < 1.0 && back.angle_deg == 180.0);
}

#[test]
fn edge_of_a_run_of_mixed_bricks_and_of_a_channel() {
    let u = DVec2::from_angle(5f64.to_radians());
    let c = DVec2::new(320.0, 240.0);
    let channel = |img: &mut RgbaImage| fill(img, &rect(c, 500.0, 60.0, 5.0), palette::CHANNEL_STEEL, 0.8);
    let mut img = ground();
    channel(&mut img);
    fill(
        &mut img,
        &rect(c - u * 175.0, 150.0, 40.0, 5.0),
        palette::brick(Colour::Red),
        0.9,
    );
    brick_from_above(&mut img, Colour::Blue, c - u * 40.0, 80.0, 5.0);
    let run = detect_edge(&img, target(EdgeClass::AnyBrick, EdgeEnd::End, 0.0, c)).expect("the run");
    assert!(run.point_px.distance(c + u * 20.0) < 1.0, "{}", run.point_px);
    assert!((run.angle_deg - 5.0).abs() < 1.0);
    assert!(
        run.blob.area_px > 150.0 * 40.0 + 120.0 * 80.0 * 0.99,
        "one blob, red and blue"
    );
    // The channel's start, with a brick laid further along that leaves the channel's sides showing.
    let mut img = ground();
    channel(&mut img);
    fill(
        &mut img,
        &rect(c, 150.0, 40.0, 5.0),
        palette::brick(Colour::Red),
        0.9,
    );
    let near = c - u * 240.0 + DVec2::new(0.0, 20.0);
    let start = detect_edge(&img, target(EdgeClass::Steel, EdgeEnd::Start, 0.0, near)).expect("steel");
    assert!(start.point_px.distance(c - u * 250.0) < 1.0, "{}", start.point_px);
    assert!((start.angle_deg - 5.0).abs() < 1.0);
}

#[test]
fn a_blob_without_an_axis_takes_the_run_direction() {
    let mut img = ground();
    fill(
        &mut img,
        &rect(DVec2::new(320.0, 240.0), 60.0, 60.0, 0.0),
        palette::brick(Colour::Green),
        0.8,
    );
    let t = target(
        EdgeClass::Brick(Colour::Green),
        EdgeEnd::End,
        90.0,
        DVec2::new(320.0, 240.0),
    );
    let found = detect_edge(&img, t).expect("a square");
    assert!((found.angle_deg - 90.0).abs() < 1e-9);
    assert!(
        found.point_px.distance(DVec2::new(320.0, 270.0)) < 1.0,
        "{}",
        found.point_px
    );
}

#[test]
fn nothing_is_found_on_plain_ground_or_in_tiny_images() {
    let any = target(EdgeClass::AnyBrick, EdgeEnd::End, 0.0, DVec2::ZERO);
    let steel = EdgeTarget {
        class: EdgeClass::Steel,
        ..any
    };
    for img in [
        ground(),
        RgbaImage::new(0, 0),
        RgbaImage::new(1, 1),
        canvas(1, 1, palette::PLATE, 1.0),
    ] {
        assert!(detect_pick(&img, None).is_none());
        assert!(detect_pick(&img, Some(Colour::Red)).is_none());
        assert!(detect_front(&img, Colour::Orange).is_none());
        assert!(detect_edge(&img, any).is_none() && detect_edge(&img, steel).is_none());
        assert!(blobs(&plate_mask(&img), 0).len() <= 1);
    }
}

/// Run with `--ignored --nocapture` to see the time per VGA frame (the dev profile builds this
/// crate at opt-level 2 and imageproc at 3, close to release).
#[test]
#[ignore = "timing, for reading by hand"]
fn time_per_vga_frame() {
    let mut img = ground();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..40 {
        let c = DVec2::new(rng.random_range(40.0..600.0), rng.random_range(40.0..440.0));
        let colour = Colour::ALL[rng.random_range(0..4)];
        brick_from_above(
            &mut img,
            colour,
            c,
            rng.random_range(10.0..50.0),
            rng.random_range(0.0..180.0),
        );
    }
    let mask = plate_mask(&img);
    let time = |name: &str, f: &dyn Fn()| {
        let t = std::time::Instant::now();
        for _ in 0..20 {
            f();
        }
        eprintln!("{name}: {:.2} ms", t.elapsed().as_secs_f64() * 1000.0 / 20.0);
    };
    time("plate_mask", &|| drop(plate_mask(&img)));
    time("blobs", &|| drop(blobs(&mask, 30)));
    time("any_brick_mask", &|| drop(any_brick_mask(&img)));
    time("detect_pick(None)", &|| drop(detect_pick(&img, None)));
    time("detect_pick(Red)", &|| drop(detect_pick(&img, Some(Colour::Red))));
    time("detect_front", &|| drop(detect_front(&img, Colour::Red)));
    let t = target(EdgeClass::AnyBrick, EdgeEnd::End, 0.0, DVec2::new(320.0, 240.0));
    time("detect_edge", &|| drop(detect_edge(&img, t)));
}

#[test]
fn line_follows_a_channel_past_a_neighbour_outside_its_corridor() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..40 {
        let angle = rng.random_range(-80.0..80.0f64);
        let dir = DVec2::from_angle(angle.to_radians());
        let centre = DVec2::new(320.0, 240.0)
            + DVec2::new(rng.random_range(-20.0..20.0), rng.random_range(-20.0..20.0));
        let mut img = ground();
        // A channel 40 px wide and 300 long, and a neighbour well outside its corridor.
        fill(
            &mut img,
            &rect(centre, 300.0, 40.0, angle),
            palette::CHANNEL_STEEL,
            0.8,
        );
        fill(
            &mut img,
            &rect(centre + dir.perp() * 90.0, 300.0, 30.0, angle + 10.0),
            palette::CHANNEL_STEEL,
            0.8,
        );
        // The plan is 4 px off across and 3 degrees off in direction.
        let near = centre + dir.perp() * 4.0;
        let t = EdgeTarget {
            band_px: Some(30.0),
            ..target(EdgeClass::Steel, EdgeEnd::Start, angle + 3.0, near)
        };
        let found = edge::detect_line(&img, t, -100.0, 100.0).expect("a line");
        let off = (found.point_px - centre).perp_dot(dir);
        assert!(off.abs() < 0.6, "{angle}: {off} px across");
        let turn = normalise_axis_deg(found.angle_deg - angle);
        assert!(turn.abs() < 0.5, "{angle}: {turn} deg");
    }
    // No corridor, no line.
    let t = target(EdgeClass::Steel, EdgeEnd::Start, 0.0, DVec2::new(320.0, 240.0));
    assert!(
        edge::detect_line(
            &ground(),
            EdgeTarget {
                band_px: Some(10.0),
                ..t
            },
            -50.0,
            50.0
        )
        .is_none()
    );
    assert!(edge::detect_line(&ground(), t, -50.0, 50.0).is_none());
}
