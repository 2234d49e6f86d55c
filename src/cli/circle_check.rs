//! A circle given by hand checked against the drop edge under it, as the main job and `stereo` use it as
//! given: one cheap pass at the circle ([`check`]), the full refinement only when that pass does not find the
//! edge within [`CHECK_TOLERANCE_PX`]; a warning when the edge gives another circle, or none.

use crate::detect::refine::{check, circle_difference, CircleCheck};
use crate::detect::RefineConfig;
use crate::drop::DropCircle;
use crate::error::Error;
use crate::image_buf::LinearImage;

/// A given circle whose refined circle differs by more than this (centre or radius, px) gets a warning.
pub const CHECK_TOLERANCE_PX: f64 = 0.5;

/// What the drop edge under a given circle says.
#[derive(Debug)]
pub struct EdgeCheck {
    /// The circle the drop's edge gives (one pass, or the full refinement); `None` when no edge was found.
    pub refined: Option<DropCircle>,
    /// A warning (without the `warning: ` prefix) when the edge gives a circle more than
    /// [`CHECK_TOLERANCE_PX`] away, or none.
    pub warning: Option<String>,
}

/// `given` (named by the flag `flag`, e.g. `--center/--radius`) checked against the drop edge under it on
/// `photo`; `pass` writes a circle as the flags that take it, for the warning's advice.
pub fn check_given(
    photo: &LinearImage,
    given: &DropCircle,
    config: &RefineConfig,
    flag: &str,
    pass: impl Fn(&DropCircle) -> String,
) -> EdgeCheck {
    match check(photo, given, config, CHECK_TOLERANCE_PX) {
        CircleCheck::Agrees { circle } => EdgeCheck { refined: Some(circle), warning: None },
        CircleCheck::Refined(Ok(r)) => {
            let d = circle_difference(given, &r.circle);
            let warning = (d > CHECK_TOLERANCE_PX).then(|| {
                format!(
                    "the drop's edge under {flag} {} gives the circle {} ({d:.2} px away); --refine uses it, or \
                     pass it as {}",
                    show(given),
                    show(&r.circle),
                    pass(&r.circle)
                )
            });
            EdgeCheck { refined: Some(r.circle), warning }
        }
        CircleCheck::Refined(Err(e)) => {
            let why = match e {
                Error::InvalidParameter { reason, .. } => reason,
                other => other.to_string(),
            };
            EdgeCheck { refined: None, warning: Some(format!("{flag} {}: {why}; is there a drop there?", show(given))) }
        }
    }
}

/// `x,y r R` with two decimals, as the messages print circles.
#[must_use]
pub fn show(c: &DropCircle) -> String {
    format!("{:.2},{:.2} r {:.2}", c.center.x, c.center.y, c.radius_px)
}
