//! Yaw, pitch and roll of a view in the drop frame (`docs/PHYSICS.md` section 1).
//!
//! Yaw ψ turns right, pitch θ turns up: forward f = (sin ψ cos θ, −sin θ, cos ψ cos θ), right
//! r = (cos ψ, 0, −sin ψ), down d = f × r. Roll ρ turns the view clockwise about f as seen from behind it
//! (r towards d), so the scene appears turned anticlockwise in the image.

use glam::{DMat3, DVec3};

/// A view's orientation, radians.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Orientation {
    /// Yaw ψ: positive turns right.
    pub yaw: f64,
    /// Pitch θ: positive turns up.
    pub pitch: f64,
    /// Roll ρ: positive turns the view clockwise about its forward axis.
    pub roll: f64,
}

impl Orientation {
    /// From degrees, as typed at the command line.
    #[must_use]
    pub fn from_degrees(yaw: f64, pitch: f64, roll: f64) -> Self {
        Self { yaw: yaw.to_radians(), pitch: pitch.to_radians(), roll: roll.to_radians() }
    }

    /// The view's axes in the drop frame as columns (right, down, forward): a right-handed rotation taking
    /// view-frame vectors to the drop frame.
    #[must_use]
    pub fn drop_from_view(&self) -> DMat3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        let forward = DVec3::new(sy * cp, -sp, cy * cp);
        let right = DVec3::new(cy, 0.0, -sy);
        let down = forward.cross(right);
        let (sr, cr) = self.roll.sin_cos();
        DMat3::from_cols(right * cr + down * sr, down * cr - right * sr, forward)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_turns_right_and_pitch_turns_up() {
        let m = Orientation::from_degrees(90.0, 0.0, 0.0).drop_from_view();
        assert!((m.z_axis - DVec3::X).length() < 1e-15, "yaw 90° looks along +x (right)");
        let m = Orientation::from_degrees(0.0, 90.0, 0.0).drop_from_view();
        assert!((m.z_axis + DVec3::Y).length() < 1e-15, "pitch 90° looks along −y (up)");
        let m = Orientation::default().drop_from_view();
        assert!((m - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-15), "no turn: the drop's axes");
    }

    #[test]
    fn every_orientation_is_a_right_handed_rotation() {
        for (y, p, r) in [(10.0, 20.0, 30.0), (-120.0, 80.0, -45.0), (179.0, -89.0, 90.0)] {
            let m = Orientation::from_degrees(y, p, r).drop_from_view();
            assert!((m * m.transpose() - DMat3::IDENTITY).abs_diff_eq(DMat3::ZERO, 1e-14));
            assert!((m.determinant() - 1.0).abs() < 1e-14);
        }
    }

    #[test]
    fn positive_roll_turns_right_towards_down() {
        let m = Orientation::from_degrees(0.0, 0.0, 90.0).drop_from_view();
        assert!((m.x_axis - DVec3::Y).length() < 1e-15);
    }
}
