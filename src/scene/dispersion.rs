//! Indices of refraction that depend on wavelength: Sellmeier and Cauchy equations, an Abbe
//! number with `n_d`, sampled (wavelength, index) lists, and named glasses from their published
//! coefficients. Caustica transports RGB, so a dispersive dielectric renders with its index at
//! [`RGB_WAVELENGTH`] and the loader says so; the spectral transport that splits white light is
//! not built yet.
//!
//! In a scene, an `int_ior` or `ext_ior` is dispersive when it is a `<spectrum>` of
//! `wavelength:index` pairs (nm, interpolated linearly, held constant beyond the ends, as
//! Mitsuba's other spectra) or a string: `glass-NAME` (the catalogue below), `sellmeier: B1, C1,
//! B2, C2, …` (C in µm²), `cauchy: A, B[, C]` (`n = A + B/λ² + C/λ⁴`, λ in µm) or
//! `abbe: n_d, V_d`. Mitsuba's own names (`bk7` = 1.5046, …) keep their constant values.

/// The wavelength (nm) at which RGB transport takes a dispersive index.
pub const RGB_WAVELENGTH: f64 = 550.0;

/// Fraunhofer lines (nm): helium d, hydrogen F and C (the Abbe number's).
pub const D_LINE: f64 = 587.5618;
pub const F_LINE: f64 = 486.1327;
pub const C_LINE: f64 = 656.2725;

/// An index of refraction as a function of wavelength.
#[derive(Clone, Debug, PartialEq)]
pub enum Dispersion {
    /// `n² = 1 + Σ Bᵢ λ² / (λ² − Cᵢ)`, λ in µm, pairs `(Bᵢ, Cᵢ)` with `Cᵢ` in µm².
    Sellmeier(Vec<(f64, f64)>),
    /// `n = A + B/λ² + C/λ⁴`, λ in µm.
    Cauchy { a: f64, b: f64, c: f64 },
    /// `(wavelength nm, index)` pairs, increasing in wavelength.
    Sampled(Vec<(f64, f64)>),
}

impl Dispersion {
    /// The index at `nm` nanometres. Cost: O(terms) (O(log n) for sampled lists).
    pub fn ior(&self, nm: f64) -> f64 {
        let um2 = (nm * 1e-3) * (nm * 1e-3);
        match self {
            Dispersion::Sellmeier(terms) => {
                (1.0 + terms.iter().map(|&(b, c)| b * um2 / (um2 - c)).sum::<f64>()).max(0.0).sqrt()
            }
            Dispersion::Cauchy { a, b, c } => a + b / um2 + c / (um2 * um2),
            Dispersion::Sampled(pairs) => {
                let i = pairs.partition_point(|&(w, _)| w < nm);
                match i {
                    0 => pairs[0].1,
                    i if i >= pairs.len() => pairs[pairs.len() - 1].1,
                    i => {
                        let ((w0, n0), (w1, n1)) = (pairs[i - 1], pairs[i]);
                        n0 + (n1 - n0) * (nm - w0) / (w1 - w0)
                    }
                }
            }
        }
    }

    /// The Cauchy curve `A + B/λ²` with index `n_d` at the d line and Abbe number
    /// `V_d = (n_d − 1)/(n_F − n_C)`.
    pub fn from_abbe(n_d: f64, v_d: f64) -> Dispersion {
        let inv2 = |nm: f64| 1.0 / ((nm * 1e-3) * (nm * 1e-3));
        let b = (n_d - 1.0) / v_d / (inv2(F_LINE) - inv2(C_LINE));
        Dispersion::Cauchy { a: n_d - b * inv2(D_LINE), b, c: 0.0 }
    }

    /// The Abbe number `V_d` of this index.
    pub fn abbe_number(&self) -> f64 {
        (self.ior(D_LINE) - 1.0) / (self.ior(F_LINE) - self.ior(C_LINE))
    }

    /// Parses the string forms (see the module); `Ok(None)` for a string that is none of them
    /// (a constant material name, for the caller).
    pub fn parse(text: &str) -> Result<Option<Dispersion>, String> {
        let t = text.trim();
        let lower = t.to_ascii_lowercase();
        if let Some(name) = lower.strip_prefix("glass-") {
            return named_glass(name).map(Some).ok_or_else(|| format!("unknown glass '{t}' (known: {GLASS_NAMES})"));
        }
        let Some((form, rest)) = lower.split_once(':') else { return Ok(None) };
        let numbers: Vec<f64> = rest
            .split(',')
            .map(|s| s.trim().parse::<f64>().map_err(|_| format!("'{}' is not a number in '{t}'", s.trim())))
            .collect::<Result<_, _>>()?;
        if numbers.iter().any(|v| !v.is_finite()) {
            return Err(format!("'{t}' holds a number that is not finite"));
        }
        let d = match (form.trim(), numbers.as_slice()) {
            ("sellmeier", n) if !n.is_empty() && n.len() % 2 == 0 => {
                Dispersion::Sellmeier(n.chunks_exact(2).map(|p| (p[0], p[1])).collect())
            }
            ("sellmeier", _) => return Err(format!("'{t}': Sellmeier coefficients come in pairs B, C")),
            ("cauchy", [a, b]) => Dispersion::Cauchy { a: *a, b: *b, c: 0.0 },
            ("cauchy", [a, b, c]) => Dispersion::Cauchy { a: *a, b: *b, c: *c },
            ("cauchy", _) => return Err(format!("'{t}': a Cauchy index is A, B or A, B, C")),
            ("abbe", [n_d, v]) if *n_d > 1.0 && *v > 0.0 => Dispersion::from_abbe(*n_d, *v),
            ("abbe", _) => return Err(format!("'{t}': an Abbe index is n_d > 1, V_d > 0")),
            _ => return Ok(None),
        };
        // the visible range must give a usable index
        for nm in [360.0, 550.0, 830.0] {
            let n = d.ior(nm);
            if !(n > 0.0) || !n.is_finite() {
                return Err(format!("'{t}' gives the index {n} at {nm} nm"));
            }
        }
        Ok(Some(d))
    }
}

/// The named glasses, for messages.
pub const GLASS_NAMES: &str = "bk7, baf10, fk51a, lasf9, f5, sf5, sf10, sf11, fused-silica, diamond, water";

/// A glass of the catalogue by name (case-insensitive), from its published coefficients:
/// SCHOTT's Sellmeier fits for N-BK7, N-BAF10, N-FK51A, N-LASF9, F5, N-SF5, N-SF10, N-SF11;
/// Malitson (1965) for fused silica; Peter (1923) for diamond; Daimon & Masumura (2007) for
/// water at 20 °C (all as refractiveindex.info lists them).
pub fn named_glass(name: &str) -> Option<Dispersion> {
    let s = |t: &[(f64, f64)]| Some(Dispersion::Sellmeier(t.to_vec()));
    match name.trim().to_ascii_lowercase().as_str() {
        "bk7" | "n-bk7" => s(&[(1.03961212, 0.00600069867), (0.231792344, 0.0200179144), (1.01046945, 103.560653)]),
        "baf10" | "n-baf10" => s(&[(1.5851495, 0.00926681282), (0.143559385, 0.0424489805), (1.08521269, 105.613573)]),
        "fk51a" | "n-fk51a" => {
            s(&[(0.971247817, 0.00472301995), (0.216901417, 0.0153575612), (0.904651666, 168.68133)])
        }
        "lasf9" | "n-lasf9" => s(&[(2.00029547, 0.0121426017), (0.298926886, 0.0538736236), (1.80691843, 156.530829)]),
        "f5" => s(&[(1.3104463, 0.00958633048), (0.19603426, 0.0457627627), (0.96612977, 115.011883)]),
        "sf5" | "n-sf5" => s(&[(1.52481889, 0.011254756), (0.187085527, 0.0588995392), (1.42729015, 129.141675)]),
        "sf10" | "n-sf10" => s(&[(1.62153902, 0.0122241457), (0.256287842, 0.0595736775), (1.64447552, 147.468793)]),
        "sf11" | "n-sf11" => s(&[(1.73759695, 0.013188707), (0.313747346, 0.0623068142), (1.89878101, 155.23629)]),
        "fused-silica" | "fused_silica" | "silica" => s(&[
            (0.6961663, 0.0684043 * 0.0684043),
            (0.4079426, 0.1162414 * 0.1162414),
            (0.8974794, 9.896161 * 9.896161),
        ]),
        "diamond" => s(&[(0.3306, 0.1750 * 0.1750), (4.3356, 0.1060 * 0.1060)]),
        "water" => s(&[
            (5.684027565e-1, 5.101829712e-3),
            (1.726177391e-1, 1.821153936e-2),
            (2.086189578e-2, 2.620722293e-2),
            (1.130748688e-1, 1.069792721e1),
        ]),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published n_d (587.56 nm) and Abbe numbers of the catalogue's glasses.
    #[test]
    fn the_catalogue_gives_the_published_indices() {
        for (name, n_d, v_d) in [
            ("bk7", 1.5168, 64.17),
            ("baf10", 1.6700, 47.11),
            ("fk51a", 1.4866, 84.47),
            ("lasf9", 1.8503, 32.17),
            ("f5", 1.6034, 38.03),
            ("sf5", 1.6727, 32.25),
            ("sf10", 1.7283, 28.53),
            ("sf11", 1.7847, 25.68),
            ("fused-silica", 1.4585, 67.82),
        ] {
            let g = named_glass(name).unwrap();
            assert!((g.ior(D_LINE) - n_d).abs() < 3e-4, "{name}: n_d {} vs {n_d}", g.ior(D_LINE));
            assert!((g.abbe_number() - v_d).abs() < 0.3, "{name}: V_d {} vs {v_d}", g.abbe_number());
        }
        // diamond and water at the sodium D line
        assert!((named_glass("diamond").unwrap().ior(589.3) - 2.4175).abs() < 2e-3);
        assert!((named_glass("water").unwrap().ior(589.3) - 1.3330).abs() < 5e-4);
        // normal dispersion: the index falls with wavelength across the visible range
        for name in GLASS_NAMES.split(", ") {
            let g = named_glass(name).unwrap();
            let n: Vec<f64> = (0..=47).map(|i| g.ior(360.0 + 10.0 * i as f64)).collect();
            assert!(n.windows(2).all(|w| w[1] < w[0]), "{name}");
        }
    }

    #[test]
    fn the_text_forms_parse_and_bad_ones_are_errors() {
        let abbe = Dispersion::parse("abbe: 1.5168, 64.17").unwrap().unwrap();
        assert!((abbe.ior(D_LINE) - 1.5168).abs() < 1e-9 && (abbe.abbe_number() - 64.17).abs() < 1e-6);
        let c = Dispersion::parse("Cauchy: 1.5, 0.004").unwrap().unwrap();
        assert!((c.ior(500.0) - (1.5 + 0.004 / 0.25)).abs() < 1e-12);
        let s = Dispersion::parse(
            "sellmeier: 1.03961212, 0.00600069867, 0.231792344, 0.0200179144, 1.01046945, 103.560653",
        );
        assert_eq!(s.unwrap().unwrap(), named_glass("bk7").unwrap());
        assert_eq!(Dispersion::parse("glass-BK7").unwrap(), named_glass("bk7"));
        assert_eq!(Dispersion::parse("bk7").unwrap(), None, "Mitsuba's constant names are the caller's");
        for bad in [
            "glass-unobtainium",
            "sellmeier: 1, 2, 3",
            "cauchy: 1",
            "abbe: 0.5, 20",
            "cauchy: 1, x",
            "sellmeier: 1, 0.36",
        ] {
            assert!(Dispersion::parse(bad).is_err(), "{bad}");
        }
        let pairs = Dispersion::Sampled(vec![(400.0, 1.5308), (500.0, 1.5214), (600.0, 1.5163), (700.0, 1.5131)]);
        assert!((pairs.ior(550.0) - 1.51885).abs() < 1e-9);
        assert_eq!(pairs.ior(300.0), 1.5308);
        assert_eq!(pairs.ior(900.0), 1.5131);
    }
}
