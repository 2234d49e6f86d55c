//! Refractive indices of the materials a drop (or a test ball) is made of, relative to air.

/// A drop material with a known index at 589 nm (`docs/PHYSICS.md` section 1). Its names (`water`, `acrylic` or
/// `pmma`, `glass`) are clap's [`clap::ValueEnum`] names, used by the command line and the scene files alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Material {
    /// Water, μ = 1.333.
    Water,
    /// Acrylic (PMMA), μ = 1.49: its field of view exceeds 180°.
    #[value(alias = "pmma")]
    Acrylic,
    /// Crown glass, μ = 1.52.
    Glass,
}

impl Material {
    /// The refractive index relative to air at 589 nm.
    #[must_use]
    pub fn ior(self) -> f64 {
        match self {
            Self::Water => 1.333,
            Self::Acrylic => 1.49,
            Self::Glass => 1.52,
        }
    }

    /// Parses `water`, `acrylic` (or `pmma`) or `glass`, case-insensitive.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        <Self as clap::ValueEnum>::from_str(name, true).ok()
    }
}

/// The one check of an index of refraction relative to air: finite and greater than 1 (a drop denser than
/// air; μ ≤ 1 has no drop image to invert). Returns the index.
pub fn validate_ior(ior: f64) -> crate::error::Result<f64> {
    if ior.is_finite() && ior > 1.0 {
        Ok(ior)
    } else {
        Err(crate::error::Error::invalid("index of refraction", ior, "must be a finite number greater than 1"))
    }
}

/// The index given as `ior` or as `material` (at most one of them), water's by default; checked by
/// [`validate_ior`].
pub fn ior_of(ior: Option<f64>, material: Option<Material>) -> crate::error::Result<f64> {
    match (ior, material) {
        (Some(mu), None) => validate_ior(mu),
        (None, m) => Ok(m.unwrap_or(Material::Water).ior()),
        (Some(mu), Some(_)) => Err(crate::error::Error::invalid("ior/material", mu, "give one of them, not both")),
    }
}

/// Water's index at `wavelength_nm` from the Sellmeier fit of Daimon & Masumura (2007, 20 °C), valid
/// from 182 to 1129 nm: n² − 1 = Σ Aₖ λ² / (λ² − Bₖ), λ in µm.
#[must_use]
pub fn water_ior_at(wavelength_nm: f64) -> f64 {
    const TERMS: [(f64, f64); 4] = [
        (5.684_027_565e-1, 5.101_829_712e-3),
        (1.726_177_391e-1, 1.821_153_936e-2),
        (2.086_189_578e-2, 2.620_722_293e-2),
        (1.130_748_688e-1, 1.069_792_721e1),
    ];
    let l2 = (wavelength_nm * 1e-3).powi(2);
    (1.0 + TERMS.iter().map(|(a, b)| a * l2 / (l2 - b)).sum::<f64>()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::assert_close;

    #[test]
    fn water_dispersion_matches_check_values() {
        for (nm, n) in [(450.0, 1.33961), (550.0, 1.33468), (650.0, 1.33167)] {
            assert_close(water_ior_at(nm), n, 5e-5, &format!("water at {nm} nm"));
        }
        // docs/PHYSICS.md's Fraunhofer-line values (C 1.3312, D 1.3330, F 1.3371) come from a handbook table,
        // not from this fit: the fit gives 1.33151, 1.33335, 1.33749, i.e. 3.1e-4, 3.5e-4, 3.9e-4 higher. Both
        // put the D line within 4e-4 of the 1.333 used as water's default index.
        for (nm, handbook, fit) in [(656.3, 1.3312, 1.33151), (589.3, 1.3330, 1.33335), (486.1, 1.3371, 1.33749)] {
            assert_close(water_ior_at(nm), fit, 1e-5, &format!("fit at {nm} nm"));
            assert_close(water_ior_at(nm), handbook, 4e-4, &format!("handbook at {nm} nm"));
        }
    }

    #[test]
    fn names_parse() {
        assert_eq!(Material::from_name("Water"), Some(Material::Water));
        assert_eq!(Material::from_name("acrylic").map(Material::ior), Some(1.49));
        assert_eq!(Material::from_name("ice"), None);
        assert_eq!(Material::from_name("PMMA"), Some(Material::Acrylic));
    }

    #[test]
    fn an_index_must_be_finite_and_above_1() {
        for bad in [1.0, 0.9, -1.3, f64::NAN, f64::INFINITY] {
            assert!(validate_ior(bad).is_err(), "{bad}");
        }
        assert_eq!(validate_ior(1.333).unwrap(), 1.333);
        assert_eq!(ior_of(None, Some(Material::Glass)).unwrap(), 1.52);
        assert_eq!(ior_of(None, None).unwrap(), 1.333);
        assert!(ior_of(Some(1.4), Some(Material::Glass)).is_err());
    }
}
