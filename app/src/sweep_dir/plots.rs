//! A sweep's plots, for the reader who would rather look than read a table: `points.png`, each
//! trial's points by variant with the mean and its standard error, and `completion.png`, when
//! each trial's walls were done. Both are drawn with `plotters` on a bitmap, with the Ubuntu font
//! egui already ships, so that no system font is needed.

use std::path::Path;
use std::sync::Once;

use anyhow::anyhow;
use mason_sim::TrialReport;
use mason_sim::sweep::{MeanSe, TrialOutcome};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The plots' file names in the sweep directory, as `summary.md` links them.
pub const POINTS_PNG: &str = "points.png";
pub const COMPLETION_PNG: &str = "completion.png";

const FONT: &str = "sans-serif";
const WIDTH_PX: u32 = 960;
/// The height of one variant's row.
const ROW_PX: u32 = 90;
/// Room for the title, the axis and the legend.
const FRAME_PX: u32 = 130;
const UAV_WALL: RGBColor = RGBColor(31, 119, 180);
const UGV_WALL: RGBColor = RGBColor(230, 120, 20);

fn register_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The font is egui's own, compiled in: it cannot fail to parse, and a plot without text
        // is still a plot, so a failure is not worth stopping a sweep for.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

/// Each variant's finished reports, with their seeds.
fn reports(outcomes: &[TrialOutcome]) -> Vec<(u64, &TrialReport)> {
    outcomes
        .iter()
        .filter_map(|o| o.result.as_ref().ok().map(|r| (o.seed, r)))
        .collect()
}

/// Where a trial's dot sits inside its variant's row (within a quarter row of its centre), from
/// its seed: the same seed lands at the same height in every variant, so that a reader can
/// follow one seed from row to row. The Sweep tab places its markers the same way.
pub fn offset_in_row(seed: u64) -> f64 {
    let spread = (seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64;
    (spread - 0.5) * 0.5
}

/// The first variant on top, as in the summary's table.
fn row_y(row: usize, rows: usize) -> f64 {
    (rows - 1 - row) as f64
}

fn plot_error(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("cannot draw the plot: {e}")
}

/// Writes both plots into `dir`.
pub fn write(dir: &Path, variants: &[(String, Vec<TrialOutcome>)], limit_secs: f64) -> anyhow::Result<()> {
    register_font();
    points(&dir.join(POINTS_PNG), variants)?;
    completion(&dir.join(COMPLETION_PNG), variants, limit_secs)
}

fn canvas(path: &Path, rows: usize) -> DrawingArea<BitMapBackend<'_>, Shift> {
    let height_px = FRAME_PX + ROW_PX * rows.max(1) as u32;
    let area = BitMapBackend::new(path, (WIDTH_PX, height_px)).into_drawing_area();
    // Filling a fresh bitmap cannot fail.
    let _ = area.fill(&WHITE);
    area
}

/// The x range that holds every value, padded, and never empty.
fn padded_range(values: impl Iterator<Item = f64>, floor: f64, ceiling: f64) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if !lo.is_finite() {
        return floor..ceiling;
    }
    let pad = ((hi - lo) * 0.08).max(2.0);
    (lo - pad).max(floor)..(hi + pad).min(ceiling).max(lo + pad)
}

/// A chart of one row per variant (the y axis, unlabelled: each row names its variant in its
/// text) over `x`, with its mesh drawn.
fn rows_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    rows: usize,
    x_desc: &str,
) -> anyhow::Result<ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>> {
    let rows = rows.max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, (FONT, 22))
        .margin(16)
        .x_label_area_size(40)
        .build_cartesian_2d(x, -0.5..rows - 0.5)
        .map_err(plot_error)?;
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(0)
        .x_desc(x_desc)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .label_style((FONT, 15))
        .draw()
        .map_err(plot_error)?;
    Ok(chart)
}

/// `points.png`: one row per variant, a dot per trial, the mean as a bar and its standard
/// error as a band.
fn points(path: &Path, variants: &[(String, Vec<TrialOutcome>)]) -> anyhow::Result<()> {
    let area = canvas(path, variants.len());
    let all = variants
        .iter()
        .flat_map(|(_, o)| reports(o))
        .map(|(_, r)| r.points);
    let max_points = variants
        .iter()
        .flat_map(|(_, o)| reports(o))
        .map(|(_, r)| r.max_points)
        .fold(0.0, f64::max);
    let x = padded_range(all, 0.0, max_points.max(1.0) + 5.0);
    let mut chart = rows_chart(
        &area,
        "Points per trial (mean and its standard error)",
        x.clone(),
        variants.len(),
        "points",
    )?;
    for (row, (label, outcomes)) in variants.iter().enumerate() {
        let y = row_y(row, variants.len());
        let ok = reports(outcomes);
        let values: Vec<f64> = ok.iter().map(|(_, r)| r.points).collect();
        if let Some(MeanSe { mean, se, n }) = MeanSe::of(&values) {
            let se = se.unwrap_or(0.0);
            chart
                .draw_series([Rectangle::new(
                    [(mean - se, y - 0.3), (mean + se, y + 0.3)],
                    RGBAColor(0, 0, 0, 0.12).filled(),
                )])
                .map_err(plot_error)?;
            chart
                .draw_series([PathElement::new(
                    vec![(mean, y - 0.32), (mean, y + 0.32)],
                    BLACK.stroke_width(3),
                )])
                .map_err(plot_error)?;
            let text = format!("{label}: {mean:.1} ± {se:.1} over {n} trials");
            chart
                .draw_series([Text::new(text, (x.start, y + 0.45), (FONT, 16).into_font())])
                .map_err(plot_error)?;
        }
        chart
            .draw_series(ok.iter().map(|(seed, r)| {
                Circle::new(
                    (r.points, y + offset_in_row(*seed)),
                    4,
                    UAV_WALL.mix(0.7).filled(),
                )
            }))
            .map_err(plot_error)?;
    }
    area.present().map_err(plot_error)
}

/// One wall's dots in `completion.png`: its colour, where in the row, and when a trial had it
/// done.
struct Wall {
    name: &'static str,
    colour: RGBColor,
    shift_rows: f64,
    done_secs: fn(&TrialReport) -> Option<f64>,
}

/// `completion.png`: one row per variant, a dot per trial at the moment each wall was done, and
/// how many trials did not finish each wall inside the limit.
fn completion(path: &Path, variants: &[(String, Vec<TrialOutcome>)], limit_secs: f64) -> anyhow::Result<()> {
    let area = canvas(path, variants.len());
    let mut chart = rows_chart(
        &area,
        "When each wall was done",
        0.0..limit_secs.max(1.0),
        variants.len(),
        "sim time (s)",
    )?;
    for (row, (label, outcomes)) in variants.iter().enumerate() {
        let y = row_y(row, variants.len());
        let ok = reports(outcomes);
        let walls = [
            Wall {
                name: "UAV wall",
                colour: UAV_WALL,
                shift_rows: 0.12,
                done_secs: |r| r.uav_wall_done_secs,
            },
            Wall {
                name: "UGV wall",
                colour: UGV_WALL,
                shift_rows: -0.12,
                done_secs: |r| r.ugv_wall_done_secs,
            },
        ];
        let mut counts = Vec::new();
        for (index, wall) in walls.into_iter().enumerate() {
            let Wall {
                name: wall,
                colour,
                shift_rows: shift,
                done_secs,
            } = wall;
            let done: Vec<(u64, f64)> = ok
                .iter()
                .filter_map(|(s, r)| done_secs(r).map(|t| (*s, t)))
                .collect();
            counts.push(format!("{wall} done in {} of {}", done.len(), ok.len()));
            let series = chart
                .draw_series(done.iter().map(|(seed, t)| {
                    Circle::new(
                        (*t, y + shift + offset_in_row(*seed) * 0.4),
                        4,
                        colour.mix(0.75).filled(),
                    )
                }))
                .map_err(plot_error)?;
            if row == 0 {
                series
                    .label(if index == 0 {
                        "UAV wall done"
                    } else {
                        "UGV wall done"
                    })
                    .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
            }
        }
        let text = format!("{label}: {}", counts.join(", "));
        chart
            .draw_series([Text::new(text, (0.0, y + 0.45), (FONT, 16).into_font())])
            .map_err(plot_error)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 15))
        .draw()
        .map_err(plot_error)?;
    area.present().map_err(plot_error)
}
