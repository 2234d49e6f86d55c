//! A `[[drop]]`'s shape keys: `shape` (as the command line's `--shape`: sphere, spheroid:Q,
//! raindrop[:D_MM], pendant:BOND[:NEEDLE], profile:FILE.csv relative to the scene's folder), `axis` (the
//! symmetry axis, camera frame like every vector of a scene file; default up, −y: gravity down the image),
//! and a pendant drop's opaque needle (`needle_mm` long above the cap, showing `needle_radiance`); and
//! `[rain] shapes`: each rain drop's Chuang–Beard shape by size, its axis against its velocity.

use super::file::Source;
use super::values::{Finite3, Positive, Radiance};
use crate::error::{Error, Result};
use crate::render::{DropShape, Needle};
use crate::shape::{chuang_beard, Shape};
use glam::DVec3;
use std::sync::Arc;
use toml::Spanned;

/// The shape keys of one `[[drop]]` table, as read.
pub(super) struct ShapeKeys<'a> {
    pub shape: Option<&'a Spanned<String>>,
    pub axis: Option<&'a Spanned<Finite3>>,
    pub needle_mm: Option<&'a Spanned<Positive>>,
    pub needle_radiance: Option<Radiance>,
}

/// Chuang–Beard drops under this equal-volume diameter are spheres (`shape::chuang_beard`), mm.
const SPHERE_BELOW_MM: f64 = 1.0;

/// An error's message without its leading `key: ` (the scene error names the key once, with its location).
fn without_key(e: Error, key: &str) -> String {
    match e {
        Error::InvalidParameter { what, value, reason } if what == key => format!("{reason} (got {value})"),
        other => other.to_string(),
    }
}

/// The drop's shape and its equal-volume radius: `None` for a sphere (also `shape = "sphere"`, which renders
/// bit-identically to no shape); the radius is `radius_mm`, or the shape's own (a pendant drop's is set by
/// its Bond number) when `radius_mm` is not given.
pub(super) fn drop_shape(
    src: &Source<'_>,
    k: usize,
    keys: &ShapeKeys<'_>,
    radius_mm: Option<f64>,
    table_span: std::ops::Range<usize>,
) -> Result<(Option<DropShape>, f64)> {
    let key = |field: &str| format!("drop[{k}].{field}");
    let shape = match keys.shape {
        Some(text) => Shape::parse(&src.resolve_profile(text.get_ref()), &key("shape"))
            .map_err(|e| src.error(text.span(), &key("shape"), without_key(e, &key("shape"))))?,
        None => Shape::Sphere,
    };
    if shape == Shape::Sphere {
        if let Some(extra) = keys.axis.map(Spanned::span).or(keys.needle_mm.map(Spanned::span)) {
            return Err(src.error(extra, &key("shape"), "axis and needle_mm need a shape other than a sphere"));
        }
        let radius = radius_mm.ok_or_else(|| src.error(table_span, &key("radius_mm"), "is missing"))?;
        return Ok((None, radius));
    }
    let shape_span = keys.shape.map_or(table_span.clone(), Spanned::span);
    let probe = shape
        .profile(radius_mm.unwrap_or(1.0))
        .map_err(|e| src.error(shape_span.clone(), &key("shape"), e.to_string()))?;
    let radius = radius_mm.or(probe.natural_radius_mm).ok_or_else(|| {
        src.error(table_span.clone(), &key("radius_mm"), "is missing (only a pendant drop has a size of its own)")
    })?;
    let profile = if radius_mm.is_some() { shape.profile(radius) } else { Ok(probe) }
        .map_err(|e| src.error(shape_span.clone(), &key("shape"), e.to_string()))?;
    let axis = match keys.axis {
        Some(a) => DVec3::from_array(a.get_ref().0)
            .try_normalize()
            .ok_or_else(|| src.error(a.span(), &key("axis"), "must not be zero"))?,
        None => -DVec3::Y,
    };
    let drop_shape = DropShape { profile: Arc::new(profile), axis, needle: None };
    let needle = match keys.needle_mm {
        Some(n) if drop_shape.cap().is_none() => {
            return Err(src.error(
                n.span(),
                &key("needle_mm"),
                "needs a pendant drop with a needle (pendant:BOND:NEEDLE)",
            ))
        }
        Some(n) => Some(Needle {
            length_mm: n.get_ref().0,
            radiance: keys.needle_radiance.map_or([0.02; 3], |r| r.0.map(f64::from)),
        }),
        None => None,
    };
    Ok((Some(DropShape { needle, ..drop_shape }), radius))
}

/// `[rain] shapes`: whether rain drops get their Chuang–Beard shapes (`"chuang-beard"`, the default) or stay
/// spheres (`"sphere"`); the shapes' table ends at 9 mm equal-volume diameter, so `max_radius_mm` ≤ 4.5.
pub(super) fn rain_shapes(src: &Source<'_>, value: Option<&Spanned<String>>, max_radius_mm: f64) -> Result<bool> {
    let shaped = match value.map(|v| (v.get_ref().as_str(), v.span())) {
        None | Some(("chuang-beard", _)) => true,
        Some(("sphere", _)) => false,
        Some((_, span)) => return Err(src.error(span, "rain.shapes", "must be \"chuang-beard\" or \"sphere\"")),
    };
    let limit = chuang_beard::MAX_DIAMETER_MM / 2.0;
    if shaped && max_radius_mm > limit {
        let span = value.map_or(0..0, Spanned::span);
        let message =
            format!("Chuang–Beard shapes end at {limit} mm radius: lower max_radius_mm or use shapes = \"sphere\"");
        return Err(src.error(span, "rain.max_radius_mm", message));
    }
    Ok(shaped)
}

/// A bound on a Chuang–Beard drop's reach ([`DropShape::reach`], the radius about its centroid that holds
/// it) in units of its equal-volume radius, at every diameter its shape is built for (1 to 9 mm; the tests
/// check it on the profiles every 0.01 mm): what decides, before a rain drop's profile is built, whether the
/// drop can touch the image and which drops it can meet.
pub(super) const RAINDROP_REACH: f64 = 1.3;

/// Whether a rain drop of equal-volume radius `radius_mm` takes a Chuang–Beard shape when the rain's shapes
/// are on: from 1 mm diameter; below, the shape is a sphere.
pub(super) fn takes_raindrop_shape(radius_mm: f64) -> bool {
    2.0 * radius_mm >= SPHERE_BELOW_MM
}

/// The Chuang–Beard shape of a falling drop of equal-volume radius `radius_mm`, and its axis: against the
/// velocity (up when it stands still).
pub(super) fn raindrop_kind(radius_mm: f64, velocity_m_s: DVec3) -> (Shape, DVec3) {
    let axis = (-velocity_m_s).try_normalize().unwrap_or(-DVec3::Y);
    (Shape::Raindrop { diameter_mm: Some(2.0 * radius_mm) }, axis)
}

/// A falling drop's shape: Chuang–Beard for its equal-volume radius, the axis against its velocity (up when
/// it stands still); `None` (a sphere, the sphere's tracer) below 1 mm diameter, where the shape is one.
pub(super) fn raindrop_shape(radius_mm: f64, velocity_m_s: DVec3) -> Result<Option<DropShape>> {
    if !takes_raindrop_shape(radius_mm) {
        return Ok(None);
    }
    let (shape, axis) = raindrop_kind(radius_mm, velocity_m_s);
    let profile = shape.profile(radius_mm)?;
    Ok(Some(DropShape { profile: Arc::new(profile), axis, needle: None }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_raindrop_reach_bound_holds_every_chuang_beard_drop() {
        // Every diameter the rain builds a shape for, every 0.01 mm from 1 mm to the table's end.
        let mut worst: f64 = 0.0;
        let steps = ((chuang_beard::MAX_DIAMETER_MM - SPHERE_BELOW_MM) * 100.0).round() as u32;
        for k in 0..=steps {
            let radius = (SPHERE_BELOW_MM + f64::from(k) * 0.01).min(chuang_beard::MAX_DIAMETER_MM) / 2.0;
            let shape = raindrop_shape(radius, DVec3::Y).expect("a raindrop").expect("shaped from 1 mm");
            worst = worst.max(shape.reach(radius) / radius);
        }
        assert!(worst < RAINDROP_REACH, "reach {worst} equal-volume radii");
        // Not so loose that it draws the image's edge far out: the flattest drop reaches past its sphere.
        assert!(worst > 0.8 * RAINDROP_REACH, "reach {worst} equal-volume radii");
        assert!(!takes_raindrop_shape(0.499_999) && takes_raindrop_shape(0.5));
    }
}
