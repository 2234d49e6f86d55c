//! Two drops in one photo as a stereo pair (`docs/PHYSICS.md` section 5; the seed's section 7).
//!
//! - [`placement`]: each drop in 3D from its circle, Z = a / sin β, with the physical radius a or a known
//!   distance (otherwise up to scale, a = 1 mm);
//! - [`projection`]: a 3D point through a drop into the photo, exactly (non-central exit rays, a 1D root in
//!   the plane of camera, drop centre and point) or with the central model;
//! - [`triangulation`]: two rays to a point (midpoint, optimal angular error), the angular residual, and the
//!   depth uncertainty predicted from the matching precision;
//! - [`rectify`]: both drops resampled into views with one orientation whose x axis is the baseline;
//! - [`matching`]: dense NCC block matching along rows and sparse FAST-corner matches;
//! - [`mesh`]: Delaunay mesh of the points in the left view, culled, and natural-neighbour depth;
//! - [`pipeline`]: all of it from a photo and two circles, every match through two exact exit rays;
//! - [`ply`]: the points and the mesh as PLY files;
//! - [`experiment`]: a rendered scene varied one parameter at a time, compared with the renderer's depth;
//! - [`two_drops`]: the two-drop scene of the stereo tests, the example and the accuracy rows.
//!
//! Lengths are millimetres in the camera frame (OpenCV: x right, y down, z forward; the camera at the origin).

pub mod experiment;
pub mod matching;
pub mod mesh;
pub mod pipeline;
pub mod placement;
pub mod ply;
pub mod projection;
pub mod rectify;
pub mod triangulation;
pub mod two_drops;

pub use placement::{place_drop, DropScale, PlacedDrop};
pub use projection::{NoProjection, Projection, ProjectionModel, Projector};
pub use rectify::RectifiedPair;
pub use triangulation::{depth_uncertainty_at_centre, triangulate_midpoint, triangulate_optimal, Triangulated};
