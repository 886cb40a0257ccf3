//! The static site built from the mission: ground, nets, the UAV pile's U-channels, the UAV wall
//! (facade, channel floors and tapered sides) and the UGV wall's L base. Every part is a box, so
//! the renderer draws exactly what the physics collides with.

use glam::{DQuat, DVec2, DVec3};
use mason_planner::colour::WallKind;
use mason_planner::layout::Layout;
use mason_planner::mission::Mission;
use serde::Serialize;

use crate::convert::Frame;

/// What a static box is part of, for drawing and for picking it in a view.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SitePart {
    Ground,
    Net,
    UavPileChannel,
    UavWallFacade,
    UavWallChannelFloor,
    UavWallChannelSide,
    UgvWallBase,
}

/// One static box: its centre frame and half extents.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SiteBox {
    pub part: SitePart,
    pub frame: Frame,
    pub half_m: DVec3,
}

/// Thickness of thin parts (pile channel walls, wall channel sides and floors, nets).
pub const SHEET_M: f64 = 0.02;

/// Every static box of the site.
pub fn site_boxes(mission: &Mission, layout: &Layout) -> Vec<SiteBox> {
    let mut boxes = Vec::new();
    let arena = mission.arena.size_m;
    let mut push = |part, p_m: DVec3, q: DQuat, half_m: DVec3| {
        boxes.push(SiteBox {
            part,
            frame: Frame::new(p_m, q),
            half_m,
        });
    };

    // Ground, larger than the arena so nothing falls off its edge; top face at z = 0.
    let margin = 10.0;
    push(
        SitePart::Ground,
        DVec3::new(arena.x / 2.0, arena.y / 2.0, -0.5),
        DQuat::IDENTITY,
        DVec3::new(arena.x / 2.0 + margin, arena.y / 2.0 + margin, 0.5),
    );
    // The nets around the arena.
    for (centre, half) in [
        (
            DVec2::new(arena.x / 2.0, 0.0),
            DVec2::new(arena.x / 2.0, SHEET_M / 2.0),
        ),
        (
            DVec2::new(arena.x / 2.0, arena.y),
            DVec2::new(arena.x / 2.0, SHEET_M / 2.0),
        ),
        (
            DVec2::new(0.0, arena.y / 2.0),
            DVec2::new(SHEET_M / 2.0, arena.y / 2.0),
        ),
        (
            DVec2::new(arena.x, arena.y / 2.0),
            DVec2::new(SHEET_M / 2.0, arena.y / 2.0),
        ),
    ] {
        push(
            SitePart::Net,
            centre.extend(arena.z / 2.0),
            DQuat::IDENTITY,
            half.extend(arena.z / 2.0),
        );
    }

    // UAV pile: two walls per row channel, on the ground, along the pile's length.
    let pile = &mission.uav_pile;
    let pose = layout.poses.uav_pile;
    let q = DQuat::from_rotation_z(pose.yaw_rad);
    let rows = pile.rows.len() as f64;
    for r in 0..pile.rows.len() {
        let y = ((rows - 1.0) / 2.0 - r as f64) * pile.channel_spacing_m;
        for side in [-1.0, 1.0] {
            let local = DVec2::new(0.0, y + side * (pile.channel_width_m / 2.0 + SHEET_M / 2.0));
            push(
                SitePart::UavPileChannel,
                pose.transform_point(local).extend(pile.channel_height_m / 2.0),
                q,
                DVec3::new(
                    pile.base_length_m / 2.0,
                    SHEET_M / 2.0,
                    pile.channel_height_m / 2.0,
                ),
            );
        }
    }

    // UAV wall: a facade under each channel, the channel's floor on it, and its tapered sides.
    let wall = &mission.uav_wall;
    let channels = wall.channels.len();
    for (k, (run, channel)) in layout
        .runs
        .iter()
        .filter(|r| r.wall == WallKind::Uav)
        .zip(&wall.channels)
        .enumerate()
    {
        let q = DQuat::from_rotation_z(run.yaw_rad());
        let mid = run.point(run.length_m / 2.0, 0.0);
        let half_len = run.length_m / 2.0;
        push(
            SitePart::UavWallFacade,
            DVec3::new(mid.x, mid.y, (mid.z - SHEET_M) / 2.0),
            q,
            DVec3::new(half_len, wall.facade_thickness_m / 2.0, (mid.z - SHEET_M) / 2.0),
        );
        push(
            SitePart::UavWallChannelFloor,
            mid - DVec3::Z * (SHEET_M / 2.0),
            q,
            DVec3::new(half_len, channel.bottom_width_m / 2.0 + SHEET_M, SHEET_M / 2.0),
        );
        let flare = (channel.top_width_m - channel.bottom_width_m) / 2.0;
        let tilt = flare.atan2(channel.depth_m);
        let slant = channel.depth_m.hypot(flare);
        let side_dir = run.dir.perp();
        // Where channels meet at a corner, the sides stop short of the neighbour's floor.
        let trim = channel.top_width_m / 2.0 + SHEET_M;
        let (trim_start, trim_end) = (
            if k > 0 { trim } else { 0.0 },
            if k + 1 < channels { trim } else { 0.0 },
        );
        let side_mid = run.point(trim_start + (run.length_m - trim_start - trim_end) / 2.0, 0.0);
        let side_half = (run.length_m - trim_start - trim_end) / 2.0;
        for side in [-1.0, 1.0] {
            // Centre of the sheet: halfway up, halfway out, pushed out by half its thickness.
            let out = channel.bottom_width_m / 2.0 + flare / 2.0 + SHEET_M / 2.0 * tilt.cos();
            let p = side_mid.truncate() + side_dir * (side * out);
            push(
                SitePart::UavWallChannelSide,
                p.extend(mid.z + channel.depth_m / 2.0),
                q * DQuat::from_rotation_x(-side * tilt),
                DVec3::new(side_half, SHEET_M / 2.0, slant / 2.0),
            );
        }
    }

    // UGV wall: the L's thin plates on the ground.
    for run in layout.runs.iter().filter(|r| r.wall == WallKind::Ugv) {
        let mid = run.point(run.length_m / 2.0, 0.0);
        push(
            SitePart::UgvWallBase,
            DVec3::new(mid.x, mid.y, mid.z / 2.0),
            DQuat::from_rotation_z(run.yaw_rad()),
            DVec3::new(run.length_m / 2.0, run.width_m / 2.0, mid.z / 2.0),
        );
    }
    boxes
}
