//! The drop as a lens: where it is (its frame and angular radius, from the circle in the photo) and the two
//! mapping models between photo pixels and scene directions (`docs/PHYSICS.md` sections 3 and 4).
//!
//! - [`OrthoModel`]: the seed paper's orthographic model (α = 0), for when no focal length is known.
//! - [`PerspectiveModel`]: the exact central model; every pixel has its own ray. It equals the exact tracer's
//!   exit directions to ~1e-11 rad (tests/optics_agreement.rs).
//!
//! - [`InverseMethod`]: how the radial map is inverted (exact by default; a table or the closed form alone
//!   for speed, measured by `drop-undistort accuracy`).
//!
//! Both map both ways; failures ([`Miss`]) are values. Scene directions are unit vectors in the camera frame
//! pointing from the drop towards the scene point whose light reaches the pixel.

pub mod angle_profile;
pub mod circle;
pub mod frame;
pub mod model;
pub mod ortho;
pub mod perspective;
pub mod radial_inverse;

pub use angle_profile::AngleProfile;
pub use circle::DropCircle;
pub use frame::DropFrame;
pub use model::{DropModel, Miss, PixelSample, SceneSample};
pub use ortho::OrthoModel;
pub use perspective::PerspectiveModel;
pub use radial_inverse::{InverseMethod, RadialTable};
