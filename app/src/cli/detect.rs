//! `mason detect`: runs one of the seed's detectors on a PNG and prints the detection as JSON,
//! in the conventions of `docs/reference/vehicles.md` (image x right, y down, origin at the
//! top-left corner;
//! area in pixels counted; yaw of the major axis in (-90, 90] degrees), so results can be
//! compared with other tools.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use glam::DVec2;
use mason_planner::colour::Colour;
use mason_sim::vision::blob::Blob;
use mason_sim::vision::edge::{EdgeClass, EdgeEnd, EdgeTarget, detect_edge};
use mason_sim::vision::front::detect_front;
use mason_sim::vision::pick::detect_pick;
use serde::Serialize;

use super::write_output;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The image (PNG, or any format the `image` crate reads with its PNG feature).
    pub image: PathBuf,
    /// Which detector: the down camera's plate (`pick`), the side camera's channel or brick
    /// edge (`place`), or the UGV's forward colour detector (`ugv-front`).
    #[arg(long, value_enum, default_value = "pick")]
    pub kind: Kind,
    /// Brick colour (red, green, blue, orange): the plate's brick for `pick`, the blob for
    /// `ugv-front` (required there), the last laid brick for `place` (else the steel channel).
    #[arg(long, value_name = "COLOUR", value_parser = parse_colour)]
    pub colour: Option<Colour>,
    /// `place`: direction of the run in the image, degrees from image x towards image y.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 90.0,
        allow_negative_numbers = true
    )]
    pub run_dir_deg: f64,
    /// `place`: where the edge is expected, `X,Y` in pixels (default: the image centre).
    #[arg(long, value_name = "X,Y")]
    pub near: Option<String>,
    /// `place`: only the blob's pixels in a corridor this wide (pixels) about the line through
    /// `--near` along the run count.
    #[arg(long, value_name = "PX")]
    pub band: Option<f64>,
    /// Also print the blob's outer contour (pixel corners, for drawing).
    #[arg(long)]
    pub contour: bool,
    /// Write the JSON here instead of standard output.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    Pick,
    Place,
    UgvFront,
}

fn parse_colour(s: &str) -> Result<Colour, String> {
    Colour::ALL
        .into_iter()
        .find(|c| c.to_string().eq_ignore_ascii_case(s) || c.pattern_word().eq_ignore_ascii_case(s))
        .ok_or_else(|| format!("unknown colour {s:?}: expected red, green, blue or orange"))
}

fn parse_point(s: &str) -> anyhow::Result<DVec2> {
    let bad = || anyhow::anyhow!("--near {s:?}: expected X,Y in pixels, as 320,240");
    let (x, y) = s.split_once(',').ok_or_else(bad)?;
    Ok(DVec2::new(
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ))
}

/// The JSON printed: `found`, then the blob (centre, yaw, area) and for `place` the edge.
#[derive(Debug, Serialize, PartialEq)]
pub struct Output {
    pub kind: &'static str,
    pub found: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre_px: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub yaw_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub area_px: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge_point_px: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub edge_angle_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contour_px: Option<Vec<[i32; 2]>>,
}

impl Output {
    fn of(kind: &'static str, blob: Option<&Blob>) -> Output {
        Output {
            kind,
            found: blob.is_some(),
            centre_px: blob.map(|b| b.centre_px.to_array()),
            yaw_deg: blob.map(|b| b.yaw_deg),
            area_px: blob.map(|b| b.area_px),
            edge_point_px: None,
            edge_angle_deg: None,
            contour_px: blob.map(|b| b.contour.clone()),
        }
    }
}

pub fn run(args: &Args) -> anyhow::Result<ExitCode> {
    let name = args.image.display().to_string();
    let img = image::open(&args.image)
        .with_context(|| format!("{name}: cannot read the image"))?
        .to_rgba8();
    let out = match args.kind {
        Kind::Pick => Output::of("pick", detect_pick(&img, args.colour).as_ref()),
        Kind::UgvFront => {
            let colour = args
                .colour
                .context("--kind ugv-front needs --colour (red, green, blue or orange)")?;
            Output::of("ugv-front", detect_front(&img, colour).as_ref())
        }
        Kind::Place => {
            let near = match &args.near {
                Some(s) => parse_point(s)?,
                None => DVec2::new(f64::from(img.width()), f64::from(img.height())) / 2.0,
            };
            let (class, end) = match args.colour {
                Some(c) => (EdgeClass::Brick(c), EdgeEnd::End),
                None => (EdgeClass::Steel, EdgeEnd::Start),
            };
            let (s, c) = args.run_dir_deg.to_radians().sin_cos();
            let target = EdgeTarget {
                class,
                end,
                run_dir_px: DVec2::new(c, s),
                near_px: near,
                band_px: args.band.map(|b| b / 2.0),
            };
            match detect_edge(&img, target) {
                Some(e) => Output {
                    edge_point_px: Some(e.point_px.to_array()),
                    edge_angle_deg: Some(e.angle_deg),
                    ..Output::of("place", Some(&e.blob))
                },
                None => Output::of("place", None),
            }
        }
    };
    let out = Output {
        contour_px: out.contour_px.filter(|_| args.contour),
        ..out
    };
    write_output(args.out.as_deref(), &(serde_json::to_string_pretty(&out)? + "\n"))?;
    Ok(ExitCode::SUCCESS)
}
