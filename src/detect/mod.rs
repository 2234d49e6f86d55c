//! Finding the drop: from a rough circle to the exact silhouette (`refine`), and every drop in a photo
//! (`detect`), reported in the circle convention of `docs/PHYSICS.md` section 4 that `--center/--radius` take.
//!
//! - [`ellipse`]: the silhouette as an ellipse, its signed distance and a robust geometric fit;
//! - [`coarse`]: the rim within a pixel from a circle off by up to 10 % (radial edges, RANSAC);
//! - [`profile`]: the edge to a fraction of a pixel from the edge pixels' partial coverage;
//! - [`reflection`]: the rim's front reflection predicted from the photo itself;
//! - [`cone`]: the silhouette cone fitted to the edge, the circle it implies;
//! - [`refine`]: the whole refinement, with its report;
//! - `outermost`: the outermost rim that one move of a shape lines up all around (refine's faint rims);
//! - [`one_pass`]: `detect`'s cheap fit of a located rim (one edge pass, no blur search);
//! - `blur`: whether a fitted edge is blurred, without the whole refinement;
//! - [`candidates`]: where drops may be (a circular Hough transform on a pyramid);
//! - `border_votes`: its votes for centres outside the photo (a drop cut to less than half its rim);
//! - [`search`]: every drop in a photo, refined and scored;
//! - [`verify`]: whether a circle is a drop (its interior an upside-down image of the scene around it);
//! - [`scene_camera`]: the camera the scenes are checked through when none is given;
//! - [`synthetic`]: rendered test photos with exact circles, noise, blur and JPEG.

pub(crate) mod blur;
mod border_votes;
pub mod candidates;
pub mod coarse;
pub mod cone;
pub mod ellipse;
pub mod one_pass;
mod outermost;
pub mod profile;
pub mod refine;
pub mod reflection;
pub mod scene_camera;
pub mod search;
pub mod synthetic;
pub mod verify;

pub use cone::ConeFit;
pub use ellipse::{Ellipse, EllipseAxes};
pub use profile::SectorEdge;
pub use refine::{refine, RefineConfig, Refined};
pub use scene_camera::SceneCheck;
pub use search::{detect, detect_with_check, DetectConfig, Detection};
