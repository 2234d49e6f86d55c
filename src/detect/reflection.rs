//! The rim's front reflection predicted from the photo itself.
//!
//! Just inside a sphere's silhouette the camera ray meets the surface at an impact s = sin i close to 1 and
//! its mirror image leaves at a deviation ψ = π − 2i from the ray, turned away from the drop's axis, with the
//! Fresnel reflectance R(s) (docs/PHYSICS.md section 7). With the world far away (a drop is millimetres from
//! the lens, the scene metres), what the reflected ray r̂ sees is what the photo shows at the pinhole
//! projection K r̂ of that direction, as long as it falls inside the photo (and off the drop, which a ray
//! turned outward always is). So the reflection needs no model there: it is predicted, R(s)·P(K r̂), P the
//! photo bilinear. ψ sweeps 0 → 30° within the outer 0.4 px of a 12 px drop, 7 px of a 200 px one, so at
//! f = 2400 px the photo must reach f·tan ψ, up to 1400 px, from the drop for the whole sweep;
//! [`Reflection::reach`] says how far a photo does along one direction.

use crate::camera::Intrinsics;
use crate::image_buf::LinearImage;
use crate::optics::reflectance_unpolarized;
use glam::{DVec2, DVec3};

/// Margin kept from the photo's border by a lookup, px (bilinear support and the pixel's own spread).
const BORDER_PX: f64 = 2.0;

/// The photo and camera the reflection is read from, for one drop.
#[derive(Clone, Copy, Debug)]
pub struct Reflection<'a> {
    image: &'a LinearImage,
    camera: Intrinsics,
    /// The unit ray through the drop's centre (the reflection turns away from it).
    axis: DVec3,
    ior: f64,
}

impl<'a> Reflection<'a> {
    /// For the drop whose silhouette is centred at `center` px in `image`, taken by `camera`, of index `ior`.
    #[must_use]
    pub fn new(image: &'a LinearImage, camera: Intrinsics, center: DVec2, ior: f64) -> Self {
        Self { image, camera, axis: camera.ray_of_pixel(center), ior }
    }

    /// The unit direction the front surface mirrors the camera ray through `pixel` into at impact `s`.
    #[must_use]
    pub fn direction(&self, pixel: DVec2, s: f64) -> DVec3 {
        let d = self.camera.ray_of_pixel(pixel);
        let away = (d * d.dot(self.axis) - self.axis).normalize_or_zero();
        // cos ψ = −cos 2i = 2s² − 1, sin ψ = sin 2i = 2s cos i.
        let s = s.clamp(0.0, 1.0);
        d * (2.0 * s * s - 1.0) + away * (2.0 * s * (1.0 - s * s).sqrt())
    }

    /// R(s)·P(K r̂) for the camera ray through `pixel` at impact `s` (linear RGB); `None` where K r̂ leaves the
    /// photo (less than 2 px from its border) or meets an invalid pixel.
    #[must_use]
    pub fn radiance(&self, pixel: DVec2, s: f64) -> Option<[f64; 3]> {
        let seen = self.camera.pixel_of_ray(self.direction(pixel, s))?;
        let v = bilinear(self.image, seen)?;
        let r = reflectance_unpolarized(s, self.ior);
        Some([r * v[0], r * v[1], r * v[2]])
    }

    /// The largest deviation ψ ≤ `max_psi` (radians) whose reflection stays inside the photo for rim points
    /// `rim` (px, on the silhouette): the reflection of a band of the rim can be predicted out to there.
    #[must_use]
    pub fn reach(&self, rim: &[DVec2], max_psi: f64) -> f64 {
        let inside = |psi: f64| {
            let s = (0.5 * (std::f64::consts::PI - psi)).sin();
            rim.iter().all(|&p| self.camera.pixel_of_ray(self.direction(p, s)).is_some_and(|q| self.in_photo(q)))
        };
        let step = 0.25f64.to_radians();
        let mut psi = 0.0;
        while psi + step <= max_psi && inside(psi + step) {
            psi += step;
        }
        psi
    }

    fn in_photo(&self, q: DVec2) -> bool {
        let (w, h) = (f64::from(self.image.width), f64::from(self.image.height));
        q.x >= BORDER_PX && q.y >= BORDER_PX && q.x <= w - 1.0 - BORDER_PX && q.y <= h - 1.0 - BORDER_PX
    }
}

/// The photo bilinear at `q` (pixel centres at integers); `None` outside it or on an invalid texel.
fn bilinear(image: &LinearImage, q: DVec2) -> Option<[f64; 3]> {
    let (w, h) = (image.width, image.height);
    if !(q.x >= 0.0 && q.y >= 0.0 && q.x <= f64::from(w) - 1.0 && q.y <= f64::from(h) - 1.0) {
        return None;
    }
    let (x0, y0) = ((q.x.floor() as u32).min(w.saturating_sub(2)), (q.y.floor() as u32).min(h.saturating_sub(2)));
    let (fx, fy) = (q.x - f64::from(x0), q.y - f64::from(y0));
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let mut out = [0.0; 3];
    for (x, y, wgt) in
        [(x0, y0, (1.0 - fx) * (1.0 - fy)), (x1, y0, fx * (1.0 - fy)), (x0, y1, (1.0 - fx) * fy), (x1, y1, fx * fy)]
    {
        let v = image.get(x, y);
        if !(v[3] >= 0.999) {
            return None;
        }
        for c in 0..3 {
            out[c] += wgt * f64::from(v[c]);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reflected_direction_turns_outward_by_pi_minus_twice_the_incidence() {
        let image = LinearImage::filled(400, 300, [0.5, 0.5, 0.5, 1.0]);
        let camera = Intrinsics::from_focal_px(500.0, 400, 300, Some(DVec2::new(200.0, 150.0))).unwrap();
        let centre = DVec2::new(200.0, 150.0);
        let refl = Reflection::new(&image, camera, centre, 1.333);
        let rim = DVec2::new(230.0, 150.0);
        let s = (40f64).to_radians().cos(); // i = 50°, ψ = 80°
        let r = refl.direction(rim, s);
        let d = camera.ray_of_pixel(rim);
        assert!((r.dot(d).acos().to_degrees() - 80.0).abs() < 1e-9);
        assert!(r.x > d.x && r.y.abs() < 1e-12, "turned away from the axis: {r:?}");
        // At grazing the mirror image is the ray itself, and the level is the photo's times R → 1.
        let v = refl.radiance(rim, 1.0).unwrap();
        assert!((v[0] - 0.5).abs() < 1e-9, "{v:?}");
        assert!(refl.radiance(rim, 0.3).is_none(), "ψ of 145°: behind the camera");
        let reach = refl.reach(&[rim], 60f64.to_radians()).to_degrees();
        // K r̂ leaves the photo (x ≤ 397) where 500 tan(3.43° + ψ) = 197 px: ψ ≈ 18.1°.
        assert!((17.5..=18.25).contains(&reach), "{reach}");
    }
}
