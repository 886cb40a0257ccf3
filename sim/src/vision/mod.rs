//! CPU detectors on the rendered cameras' RGBA images: what stands behind the
//! [`Perception`](crate::perception::Perception) trait when the images are real. Plain functions
//! of an image; they know nothing of the renderer beyond the colours in [`palette`](crate::palette).
//!
//! Conventions, as `docs/reference/vehicles.md` fixes them: image x right, y down, origin at the
//! image's
//! top-left corner, pixel (i, j) centred at (i + 0.5, j + 0.5). A [`Blob`]'s area is its pixel
//! count, its centre the mean of its pixel centres, its yaw the major axis
//! 0.5 atan2(2 mu11, mu20 - mu02) in (-90, 90] degrees, as
//! [`Moments::yaw_deg`](crate::perception::polygon::Moments::yaw_deg) has it for the oracle.
//!
//! - [`masks`]: per-pixel classes in HSV (plate, each brick colour, steel), robust to the
//!   renderer's shading, and binary masks of them.
//! - [`blobs`]: 8-connected components of a mask (labelled by runs, moments summed in closed
//!   form per run) with box and outer contour (Moore-neighbour tracing); about 0.5 ms for a
//!   640 x 480 mask.
//! - [`detect_pick`]: the white plate to pick (optionally only on a brick of one colour, judged
//!   by the ring of pixels around it), chosen by
//!   [`right_candidate`](crate::perception::right_candidate).
//! - [`detect_front`]: a whole brick of one colour for the UGV's front camera, its plate merged
//!   in, chosen the same way.
//! - [`detect_edge`]: where a run of bricks or a steel channel starts or ends along the run, for
//!   placing.

pub mod blob;
mod contour;
pub mod edge;
pub mod front;
mod label;
pub mod masks;
pub mod pick;

#[cfg(test)]
mod draw;
#[cfg(test)]
mod tests;

pub use blob::{Blob, PixelBox, blobs};
pub use edge::{EdgeClass, EdgeEnd, EdgeFound, EdgeTarget, detect_edge};
pub use front::detect_front;
pub use masks::{any_brick_mask, colour_mask, plate_mask, steel_mask};
pub use pick::detect_pick;
