//! Optics of a transparent sphere: Snell's law, Fresnel reflectance, the deflection of each light path, and an
//! exact vector ray tracer that is the reference every mapping model is tested against.
//!
//! Notation follows `docs/PHYSICS.md` (the project's corrected version of the seed paper): a ray meets the sphere
//! with impact parameter s = b/a in [0, 1], incidence i = asin s, refraction q = asin(s/μ), μ the drop's index
//! relative to air. Angles are radians.

pub mod deflection;
pub mod fresnel;
pub mod material;
pub mod snell;
pub mod sphere;
pub mod tracer;

pub use deflection::{
    deflection_internal, deflection_refraction, deflection_refraction_ds, field_of_view,
    impact_of_refraction_deflection, max_refraction_deflection, rainbow_impact, specular_polar_angle,
};
pub use fresnel::{
    fresnel_rs_rp, internal_transfer, reflectance_unpolarized, specular_transfer, transmittance, Polarization,
};
pub use material::Material;
pub use snell::{reflect, refract};
pub use sphere::{Ray, Sphere};
pub use tracer::{trace, trace_paths, PathKind, TracedPath};
