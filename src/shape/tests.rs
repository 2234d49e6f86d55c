//! Physics tests of the shape core: check values of `docs/PHYSICS.md` section 10, the sphere against the
//! sphere's own tracer, the spheroid against the analytic ellipsoid, volumes, energy, reciprocity and
//! silhouettes.

use super::*;
use crate::optics::{self, internal_transfer, specular_transfer, PathKind, Polarization, Ray, Sphere};
use crate::test_util::assert_close;
use glam::DVec3;
use std::f64::consts::PI;
use std::sync::Arc;

fn drop_of(shape: &Shape, radius: f64, center: DVec3, axis: DVec3) -> ShapedDrop {
    ShapedDrop { profile: Arc::new(shape.profile(radius).unwrap()), center, axis: axis.normalize(), radius }
}

fn all_paths() -> PathSet {
    PathSet { specular: true, refraction: true, max_internal: 4 }
}

#[test]
#[allow(clippy::approx_constant)] // 0.7854 is the D = 6 mm drop's top height, not π/4.
fn raindrop_matches_the_check_values() {
    // (D, axis ratio, top, base, half-width), heights from the centroid in units of a.
    for (d, ratio, top, base, half) in [
        (2.0, 0.9259, 0.9633, 0.9327, 1.0239),
        (4.0, 0.7688, 0.8759, 0.7953, 1.0869),
        (6.0, 0.6409, 0.7854, 0.6943, 1.1543),
    ] {
        let p = Shape::Raindrop { diameter_mm: Some(d) }.profile(d / 2.0).unwrap();
        let (t, b, h) = p.extents();
        assert_close(p.axis_ratio(), ratio, 6e-5, &format!("axis ratio at D = {d}"));
        assert_close(t, top, 6e-5, &format!("top at D = {d}"));
        assert_close(b, base, 6e-5, &format!("base at D = {d}"));
        assert_close(h, half, 6e-5, &format!("half-width at D = {d}"));
        if d == 4.0 {
            assert_close(-p.star_height, 0.0124, 6e-5, "centroid above the series origin at D = 4");
        }
    }
    // Monotone in D, so an outline's axis ratio gives the size.
    let ratios: Vec<f64> = (2..=18)
        .map(|k| Shape::Raindrop { diameter_mm: Some(k as f64 / 2.0) }.profile(1.0).unwrap().axis_ratio())
        .collect();
    assert!(ratios.windows(2).all(|w| w[1] < w[0]), "{ratios:?}");
}

#[test]
fn pendant_profile_keeps_its_apex_curvature_after_normalisation() {
    for bond in [0.1, 0.3, 0.5] {
        let p = Shape::Pendant { bond, needle: None }.profile(1.0).unwrap();
        let raw = pendant::integrate(bond, None, pendant::STEP).unwrap();
        // The apex (θ = π) has curvature 1/b; in units of a that is a/b, a = (3V/4π)^(1/3) b.
        let a_over_b = (3.0 * raw.volume / (4.0 * PI)).cbrt();
        let h = 1e-3;
        let (r0, r1) = (p.star_radius(PI), p.star_radius(PI - h));
        let r2 = 2.0 * (r1 - r0) / (h * h);
        assert_close((r0 - r2) / (r0 * r0), a_over_b, 1e-5, &format!("apex curvature at Bo = {bond}"));
        // The water drop's natural size: b = √Bo · 2.72 mm.
        assert_close(p.natural_radius_mm.unwrap(), a_over_b * bond.sqrt() * 2.72, 1e-12, "natural radius");
    }
}

#[test]
fn sphere_agrees_with_the_sphere_tracer_to_rounding() {
    let shape = Shape::Sphere;
    let mut worst = [0.0f64; 3];
    for (z, tilt) in [(3.0, 0.0), (40.0, 0.3), (1e3, 1.0), (1e5, 0.2)] {
        let center = DVec3::new(0.1 * z, -0.05 * z, z);
        let drop = drop_of(&shape, 1.0, center, DVec3::new(tilt, -1.0, 0.2));
        let sphere = Sphere { center, radius: 1.0 };
        let axis = center.normalize();
        let (x, y) = (axis.cross(DVec3::Y).normalize(), axis.cross(axis.cross(DVec3::Y)).normalize());
        for k in 0..400 {
            let (s, phi) = ((k as f64 / 400.0).sqrt() * 0.999, k as f64 * 2.399_963);
            let target = center + s * (phi.cos() * x + phi.sin() * y);
            let ray = Ray { origin: DVec3::ZERO, dir: target.normalize() };
            let mut got = Vec::new();
            trace_shaped_paths(&ray, &drop, 1.333, Polarization::Exact, all_paths(), |p| got.push(p)).unwrap();
            let hit = sphere.intersect(&ray).unwrap();
            let mut want = Vec::new();
            optics::trace_paths(&ray, &sphere, &hit, 1.333, (true, true, 4), |p| want.push(p));
            assert_eq!(got.len(), want.len());
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.kind, w.kind);
                worst[0] = worst[0].max(crate::geometry::angle_between(g.exit_dir, w.exit_dir));
                worst[1] = worst[1].max((g.exit - w.exit).length() / z.max(1.0));
                let t = match w.kind {
                    PathKind::Specular => specular_transfer(w.impact, 1.333),
                    PathKind::Refraction => internal_transfer(w.impact, 1.333, 0, Polarization::Exact),
                    PathKind::Internal(n) => internal_transfer(w.impact, 1.333, n, Polarization::Exact),
                };
                worst[2] = worst[2].max((g.transfer - t).abs());
            }
        }
    }
    // Rounding: directions and transfers to 1e-13, points to 1e-13 of the distance (the sphere tracer adds
    // the centre back, ε·Z). Measured: 4.7e-14 rad, 1.6e-14, 5.2e-14.
    assert!(worst[0] < 1e-13 && worst[1] < 1e-13 && worst[2] < 1e-13, "worst angle, point, transfer: {worst:?}");
}

#[test]
fn spheroid_entry_matches_the_analytic_ellipsoid() {
    for q in [0.6, 1.4] {
        let axis = DVec3::new(0.3, -1.0, 0.4).normalize();
        let center = DVec3::new(1.0, 2.0, 30.0);
        let drop = drop_of(&Shape::Spheroid { q }, 1.5, center, axis);
        let (a, c) = (1.5 * q.powf(-1.0 / 3.0), 1.5 * q.powf(2.0 / 3.0));
        for k in 0..500 {
            let t = k as f64;
            let dir = (center + 2.0 * DVec3::new((0.37 * t).sin(), (0.91 * t).cos(), 0.0)).normalize();
            let ray = Ray { origin: DVec3::ZERO, dir };
            // Ellipsoid: |p⊥|²/a² + (p·k)²/c² = 1 in coordinates about the centre: a quadratic in t.
            let f = -center;
            let split = |v: DVec3| (v - v.dot(axis) * axis, v.dot(axis));
            let ((dp, dk), (fp, fk)) = (split(dir), split(f));
            let qa = dp.length_squared() / (a * a) + dk * dk / (c * c);
            let qb = 2.0 * (dp.dot(fp) / (a * a) + dk * fk / (c * c));
            let qc = fp.length_squared() / (a * a) + fk * fk / (c * c) - 1.0;
            let disc = qb * qb - 4.0 * qa * qc;
            let got = drop.intersect(&ray);
            if disc < 0.0 {
                assert!(got.is_none(), "analytic miss, traced hit at k = {k}");
                continue;
            }
            let want_t = (-qb - disc.sqrt()) / (2.0 * qa);
            let hit = got.unwrap_or_else(|| panic!("analytic hit (disc {disc}), traced miss at k = {k}"));
            assert_close(hit.t, want_t, 1e-12 * want_t.max(1.0) / (disc / qb.powi(2)).sqrt().max(1e-3), "entry t");
            let p = dir * want_t - center;
            let (pp, pk) = split(p);
            let normal = (pp / (a * a) + pk * axis / (c * c)).normalize();
            assert!(crate::geometry::angle_between(hit.surface.normal, normal) < 1e-9, "normal at k = {k}");
        }
    }
}

/// Volume by chords: parallel rays over a grid, each chord from the entry to the far side.
fn volume_by_chords(drop: &ShapedDrop, dir: DVec3, n: usize) -> f64 {
    let r = drop.bounding_radius();
    let (x, y) = (dir.any_orthonormal_vector(), dir.cross(dir.any_orthonormal_vector()));
    let cell = 2.0 * r / n as f64;
    let mut volume = 0.0;
    for i in 0..n {
        for j in 0..n {
            let (u, v) = (-r + (i as f64 + 0.5) * cell, -r + (j as f64 + 0.5) * cell);
            let ray = Ray { origin: drop.center + u * x + v * y - 3.0 * r * dir, dir };
            if let Some(hit) = drop.intersect(&ray) {
                let (far, _) = tracer::far_side(drop, &hit.surface, dir).unwrap();
                volume += (far - drop.point(&hit.surface)).length() * cell * cell;
            }
        }
    }
    volume
}

#[test]
fn every_shape_has_its_equal_volume_and_its_centroid_at_the_centre() {
    let shapes = [
        Shape::Spheroid { q: 0.7 },
        Shape::Raindrop { diameter_mm: Some(5.0) },
        Shape::Pendant { bond: 0.3, needle: None },
    ];
    for shape in shapes {
        let drop = drop_of(&shape, 2.0, DVec3::new(0.0, 0.0, 50.0), DVec3::new(0.2, -1.0, 0.1));
        let v = volume_by_chords(&drop, DVec3::new(0.3, 0.1, 1.0).normalize(), 120);
        // Midpoint rule on a 120² grid: the rim's cells make errors of up to 1.6e-4 relative (measured).
        assert_close(v / (4.0 / 3.0 * PI * 8.0), 1.0, 5e-4, &format!("volume of {}", drop.profile.name));
    }
}

#[test]
fn energy_is_conserved_in_a_white_world() {
    // The paths' transfers plus what stays inside, is absorbed or lost add up to 1 for every ray, and what
    // stays inside falls with the cut-off.
    let shapes = [
        Shape::Raindrop { diameter_mm: Some(4.0) },
        Shape::Spheroid { q: 0.5 },
        Shape::Pendant { bond: 0.3, needle: Some(0.5) },
    ];
    for shape in shapes {
        let drop = drop_of(&shape, 1.0, DVec3::new(0.5, 0.0, 20.0), DVec3::new(0.1, -1.0, 0.3));
        for pol in [Polarization::Exact, Polarization::Scalar] {
            let mut remaining = 0.0;
            for k in 0..150 {
                let t = k as f64 * 0.618;
                let dir = (drop.center + 1.3 * DVec3::new(t.sin(), (1.7 * t).cos(), 0.0) * (k as f64 / 150.0).sqrt())
                    .normalize();
                let ray = Ray { origin: DVec3::ZERO, dir };
                let mut total = 0.0;
                let paths = PathSet { specular: true, refraction: true, max_internal: 30 };
                let Some(budget) = trace_shaped_paths(&ray, &drop, 1.333, pol, paths, |p| {
                    assert!(p.transfer >= 0.0 && p.transfer <= 1.0);
                    total += p.transfer;
                }) else {
                    continue;
                };
                let sum = total + budget.remaining + budget.absorbed + budget.lost;
                assert_close(sum, 1.0, 1e-12, &format!("energy of ray {k} in {}", drop.profile.name));
                assert!(budget.lost == 0.0, "lost light at ray {k}");
                remaining = f64::max(remaining, budget.remaining);
            }
            assert!(remaining < 0.05, "light trapped after 30 reflections: {remaining}");
        }
    }
}

#[test]
fn light_paths_are_reversible_in_every_shape() {
    let shapes = [
        Shape::Raindrop { diameter_mm: Some(6.0) },
        Shape::Spheroid { q: 1.3 },
        Shape::Pendant { bond: 0.1, needle: None },
    ];
    for shape in shapes {
        let drop = drop_of(&shape, 1.0, DVec3::new(0.0, 0.0, 10.0), DVec3::new(0.4, -1.0, 0.0));
        let mut checked = 0;
        for k in 0..200 {
            let t = k as f64 * 0.618;
            let dir =
                (drop.center + 1.2 * DVec3::new(t.sin(), (1.3 * t).cos(), 0.0) * (k as f64 / 200.0).sqrt()).normalize();
            let ray = Ray { origin: DVec3::ZERO, dir };
            for kind in [PathKind::Refraction, PathKind::Internal(1)] {
                let Some(path) = trace_shaped(&ray, &drop, 1.333, kind) else { continue };
                let back = Ray { origin: path.exit + path.exit_dir * 5.0, dir: -path.exit_dir };
                let Some(rev) = trace_shaped(&back, &drop, 1.333, kind) else { continue };
                // The reverse ray may first meet another part of the drop (concave regions): skip those.
                if (rev.entry - path.exit).length() > 1e-6 {
                    continue;
                }
                assert!((rev.exit_dir + ray.dir).length() < 1e-9, "{} {kind:?} ray {k}", drop.profile.name);
                assert!((rev.exit - path.entry).length() < 1e-9);
                checked += 1;
            }
        }
        assert!(checked > 200, "{checked} reversed paths in {}", drop.profile.name);
    }
}

#[test]
fn silhouettes_seen_from_the_side_are_the_profile() {
    // Seen along a direction perpendicular to the axis, a surface of revolution's outline is its meridian:
    // rays just inside the predicted outline hit, rays just outside miss.
    for shape in [
        Shape::Raindrop { diameter_mm: Some(4.0) },
        Shape::Spheroid { q: 0.8 },
        Shape::Pendant { bond: 0.3, needle: None },
    ] {
        let axis = DVec3::new(0.0, -1.0, 0.0);
        let drop = drop_of(&shape, 2.0, DVec3::new(0.0, 0.0, 100.0), axis);
        let view = DVec3::Z;
        for k in 1..200 {
            let theta = k as f64 / 200.0 * PI;
            if theta < drop.profile.polar.cap_theta() + 0.01 {
                continue;
            }
            let (rho, zeta) = drop.profile.meridian(theta);
            for (side, eps) in [(1.0, -1e-7), (1.0, 1e-7), (-1.0, -1e-7), (-1.0, 1e-7)] {
                let p = drop.center + 2.0 * (side * (rho + eps) * DVec3::X + zeta * axis);
                let ray = Ray { origin: p - 500.0 * view, dir: view };
                assert_eq!(
                    drop.intersect(&ray).is_some(),
                    eps < 0.0,
                    "{} at θ = {theta:.3}, ε = {eps}",
                    drop.profile.name
                );
            }
        }
    }
}

#[test]
fn disc_shares_of_a_sphere_match_the_check_values() {
    // Uniform in area over the disc, through the shaped tracer: docs/PHYSICS.md section 9's exact shares.
    let drop = drop_of(&Shape::Sphere, 1.0, DVec3::new(0.0, 0.0, 1e4), -DVec3::Y);
    let n = 4000;
    let mut share = [0.0; 5];
    for k in 0..n {
        let s = ((k as f64 + 0.5) / n as f64).sqrt();
        let ray = Ray { origin: DVec3::new(s, 0.0, 0.0), dir: DVec3::Z };
        trace_shaped_paths(
            &ray,
            &drop,
            1.333,
            Polarization::Exact,
            PathSet { specular: true, refraction: true, max_internal: 3 },
            |p| {
                let i = match p.kind {
                    PathKind::Specular => 0,
                    PathKind::Refraction => 1,
                    PathKind::Internal(n) => 1 + n as usize,
                };
                share[i] += 100.0 * p.transfer / n as f64;
            },
        );
    }
    for (got, want) in share.iter().zip([6.64, 88.37, 4.06, 0.61, 0.17]) {
        assert_close(*got, want, 0.01, "share, %");
    }
}

#[test]
fn shapes_parse_and_bad_ones_name_the_value() {
    assert_eq!(Shape::parse("sphere", "--shape").unwrap(), Shape::Sphere);
    assert_eq!(Shape::parse("spheroid:0.8", "--shape").unwrap(), Shape::Spheroid { q: 0.8 });
    assert_eq!(Shape::parse("raindrop", "--shape").unwrap(), Shape::Raindrop { diameter_mm: None });
    assert_eq!(Shape::parse("raindrop:4", "--shape").unwrap(), Shape::Raindrop { diameter_mm: Some(4.0) });
    assert_eq!(Shape::parse("pendant:0.3:0.5", "--shape").unwrap(), Shape::Pendant { bond: 0.3, needle: Some(0.5) });
    // A raindrop sized from its outline names its diameter to 0.1 µm, and the name parses back; a given one as given.
    let sized = Shape::Raindrop { diameter_mm: None }.name(1.99101346683);
    assert_eq!(sized, "raindrop:3.982");
    assert_eq!(Shape::parse(&sized, "--shape").unwrap(), Shape::Raindrop { diameter_mm: Some(3.982) });
    assert_eq!(Shape::Raindrop { diameter_mm: None }.name(2.0), "raindrop:4");
    assert_eq!(Shape::Raindrop { diameter_mm: Some(3.98202693366693) }.name(1.0), "raindrop:3.98202693366693");
    for bad in [
        "cube",
        "spheroid:",
        "spheroid:x",
        "spheroid:-1",
        "raindrop:12",
        "pendant:2",
        "pendant:0.3:0.1",
        "profile:/nonexistent.csv",
    ] {
        let message = Shape::parse(bad, "--shape").unwrap_err().to_string();
        assert!(message.starts_with("--shape") && !message.contains('\n'), "{bad}: {message}");
    }
}

#[test]
fn a_measured_profile_reproduces_the_shape_it_was_measured_from() {
    // A CSV of a 0.7 spheroid's meridian, 200 points from pole to pole (with a header and a comment).
    let (a, c) = (3.0, 2.1);
    let mut text = String::from("rho,zeta\n# a spheroid\n");
    for k in 0..=200 {
        let t = k as f64 / 200.0 * PI;
        text += &format!("{},{}\n", a * t.sin(), c * t.cos() + 5.0);
    }
    let file = std::env::temp_dir().join(format!("drop-undistort-profile-{}.csv", std::process::id()));
    std::fs::write(&file, text).unwrap();
    let shape = Shape::parse(&format!("profile:{}", file.display()), "--shape").unwrap();
    std::fs::remove_file(&file).unwrap();
    let (measured, want) = (shape.profile(1.0).unwrap(), Shape::Spheroid { q: 0.7 }.profile(1.0).unwrap());
    assert!(measured.star_height.abs() < 1e-12, "a symmetric profile's centroid is its centre");
    for k in 0..=100 {
        let theta = k as f64 / 100.0 * PI;
        // Three-point slopes on 200 knots: the Hermite interpolant is within 1e-5 of the ellipse.
        assert_close(measured.star_radius(theta), want.star_radius(theta), 1e-5, &format!("r at θ = {theta:.3}"));
    }
}

/// The map's geometry-only refraction path is `trace_shaped`'s `Refraction` path bit for bit (entry,
/// exit, direction; the transfer computed afterwards equal too), and refused where it is refused; and every
/// point of each shape's inner sphere (whose chord the searches skip) is inside the drop.
#[test]
fn the_geometry_only_refraction_path_is_the_traced_one_bit_for_bit() {
    use crate::shape::tracer::refraction_path;
    let shapes = [
        Shape::Raindrop { diameter_mm: Some(4.0) },
        Shape::Raindrop { diameter_mm: Some(8.0) },
        Shape::Spheroid { q: 0.6 },
        Shape::Pendant { bond: 0.3, needle: Some(0.5) },
    ];
    for shape in shapes {
        let drop = drop_of(&shape, 2.0, DVec3::new(0.5, -0.3, 20.0), DVec3::new(0.3, -1.0, 0.4));
        let (mut paths, mut refused) = (0, 0);
        for k in 0..400 {
            let t = k as f64 * 2.399_963;
            let offset = 2.6 * (k as f64 / 400.0).sqrt() * DVec3::new(t.cos(), t.sin(), 0.0);
            let ray = Ray { origin: DVec3::ZERO, dir: (drop.center + offset).normalize() };
            let traced = trace_shaped(&ray, &drop, 1.333, PathKind::Refraction);
            let geometry = refraction_path(&ray, &drop, 1.333);
            assert_eq!(traced.is_some(), geometry.is_some(), "{} ray {k}", drop.profile.name);
            let (Some(a), Some(b)) = (traced, geometry) else {
                refused += 1;
                continue;
            };
            assert_eq!((a.entry, a.entry_normal, a.exit, a.exit_dir), (b.entry, b.entry_normal, b.exit, b.exit_dir));
            assert_eq!((a.transfer, a.transfer_scalar), b.transfer(1.333));
            paths += 1;
        }
        assert!(paths > 150 && refused > 20, "{}: {paths} paths, {refused} refused", drop.profile.name);
        let p = &drop.profile;
        assert!(p.inner > 0.5 && p.inner < p.bound, "{}: inner {}", p.name, p.inner);
        for k in 0..=4000 {
            let theta = k as f64 / 4000.0 * PI;
            assert!(p.star_radius(theta) > p.inner, "{} at θ {theta}", p.name);
        }
    }
}

/// `ShapedDrop::meets` (what a silhouette's outline asks of each ray) answers exactly as `intersect` does,
/// over rays across and just beyond a raindrop's and a pendant drop's outline, grazing ones included.
#[test]
fn meets_answers_as_intersect_does_across_the_outline() {
    for (shape, axis) in [("raindrop:6", DVec3::NEG_Y), ("pendant:0.3:0.4", DVec3::new(0.3, -0.9, 0.2))] {
        let profile = Arc::new(Shape::parse(shape, "shape").unwrap().profile(1.0).unwrap());
        let drop = ShapedDrop { profile, center: DVec3::new(0.4, -0.2, 30.0), axis: axis.normalize(), radius: 1.0 };
        let (mut hits, mut misses) = (0, 0);
        for i in -60..=60 {
            for j in -60..=60 {
                let dir = DVec3::new(0.4 + f64::from(i) * 0.0233, -0.2 + f64::from(j) * 0.0231, 30.0).normalize();
                let ray = Ray { origin: DVec3::ZERO, dir };
                let hit = drop.intersect(&ray).is_some();
                assert_eq!(drop.meets(&ray), hit, "{shape}: ray {i},{j}");
                if hit {
                    hits += 1;
                } else {
                    misses += 1;
                }
            }
        }
        assert!(hits > 1000 && misses > 1000, "{shape}: {hits} hits, {misses} misses");
    }
}
