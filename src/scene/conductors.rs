//! Complex indices of refraction of Mitsuba's named conductor materials, as RGB.
//!
//! These are the measured spectra Mitsuba ships (mostly from Palik's handbook) reduced to linear
//! sRGB by integration against the CIE curves (the reduction Mitsuba 3's RGB mode applies), as
//! tabulated by the Tungsten renderer. Negative fit residues are clamped to zero.

use crate::math::Rgb;

#[rustfmt::skip]
const CONDUCTORS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("a-C", [2.9441, 2.22715, 1.96817], [0.887433, 0.799322, 0.815286]),
    ("Ag", [0.155265, 0.116723, 0.138381], [4.82834, 3.12225, 2.14695]),
    ("Al", [1.65746, 0.880369, 0.521229], [9.22387, 6.26952, 4.837]),
    ("AlAs", [3.6051, 3.23294, 2.21756], [0.000667025, 0.0, 0.00742612]),
    ("AlSb", [0.0, 4.14275, 4.66977], [0.0, 0.0937665, 1.30074]),
    ("Au", [0.143119, 0.374957, 1.44248], [3.98316, 2.38572, 1.60322]),
    ("Be", [4.18506, 3.18506, 2.78409], [3.83544, 3.01013, 2.86901]),
    ("Cr", [4.36968, 2.9167, 1.6547], [5.20643, 4.23136, 3.75495]),
    ("CsI", [2.1449, 1.70232, 1.66242], [0.0, 0.0, 0.0]),
    ("Cu", [0.200438, 0.924033, 1.10221], [3.91295, 2.45285, 2.14219]),
    ("Cu2O", [3.54928, 2.95206, 2.73692], [0.113218, 0.194666, 0.600168]),
    ("CuO", [3.24538, 2.44963, 2.19741], [0.520274, 0.570737, 0.717225]),
    ("d-C", [2.71125, 2.31858, 2.22886], [0.0, 0.0, 0.0]),
    ("Hg", [2.39893, 1.44003, 0.909551], [6.32763, 4.37194, 3.42179]),
    ("HgTe", [4.77953, 3.231, 2.66003], [1.63198, 1.58082, 1.72958]),
    ("Ir", [3.08641, 2.08219, 1.61789], [5.59215, 4.06718, 3.26726]),
    ("K", [0.0640493, 0.0464101, 0.0381842], [2.10422, 1.34894, 0.913211]),
    ("Li", [0.265787, 0.19561, 0.22092], [3.54017, 2.31113, 1.66859]),
    ("MgO", [2.08959, 1.65072, 1.59488], [0.0, 0.0, 0.0]),
    ("Mo", [4.4837, 3.52546, 2.77608], [4.11113, 3.42087, 3.1506]),
    ("Na", [0.0602665, 0.0561412, 0.0619909], [3.17929, 2.11248, 1.57909]),
    ("Nb", [3.42014, 2.79019, 2.39559], [3.44138, 2.73764, 2.57991]),
    ("Ni", [2.36728, 1.66336, 1.46706], [4.49883, 3.05016, 2.34543]),
    ("Rh", [2.5858, 1.86019, 1.55443], [6.78229, 4.70295, 3.97609]),
    ("Se-e", [5.72427, 4.1654, 4.08161], [0.871375, 1.10528, 1.56478]),
    ("Se", [4.05926, 2.84269, 2.82076], [0.754379, 0.638515, 0.521587]),
    ("SiC", [3.17235, 2.52597, 2.47936], [7.284e-07, 0.0, 1.0015e-05]),
    ("SnTe", [4.52519, 1.98115, 1.28168], [0.0, 0.0, 0.0]),
    ("Ta", [2.06258, 2.39309, 2.62807], [2.40805, 1.74137, 1.94704]),
    ("Te-e", [7.50904, 4.29646, 2.36987], [5.58421, 4.94762, 3.99751]),
    ("Te", [7.39084, 4.4821, 2.63707], [3.25614, 3.52739, 3.29217]),
    ("ThF4", [1.83072, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("TiC", [3.70047, 2.83744, 2.5823], [3.26569, 2.35156, 2.17279]),
    ("TiN", [1.64847, 1.15045, 1.37978], [3.36846, 1.94349, 1.10201]),
    ("TiO2-e", [3.10656, 2.51316, 2.58238], [2.89537e-05, 0.0, 0.000177556]),
    ("TiO2", [3.45662, 2.80171, 2.90515], [0.000102666, 0.0, 0.00063569]),
    ("VC", [3.65757, 2.75273, 2.53268], [3.06835, 2.19867, 1.96318]),
    ("VN", [2.8656, 2.11918, 1.94008], [3.03233, 2.05611, 1.61629]),
    ("V", [4.27751, 3.51315, 2.76113], [3.49118, 2.88936, 3.1117]),
    ("W", [4.3707, 3.3003, 2.99827], [3.50068, 2.60487, 2.27319]),
];

/// Every name [`named_conductor`] accepts, for messages.
pub const CONDUCTOR_NAMES: &str = "none, a-C, Ag, Al, AlAs, AlSb, Au, Be, Cr, CsI, Cu, Cu2O, CuO, d-C, Hg, HgTe, Ir, K, Li, MgO, Mo, Na, Nb, Ni, Rh, Se-e, Se, SiC, SnTe, Ta, Te-e, Te, ThF4, TiC, TiN, TiO2-e, TiO2, VC, VN, V, W";

/// A measured spectrum: `(nm, value)` points in increasing wavelength.
pub type MeasuredSpectrum = &'static [(f32, f32)];

/// The measured `(eta, k)` spectra (`(nm, value)` points, linear between, zero outside) of a
/// Mitsuba material name, as Mitsuba 3's spectral variants read them: the name's own data, a
/// `_palik` name's base where their numbers agree, a name Mitsuba only has as `_palik` (`Na`,
/// `Ni`, `V`) from that. `None` for `none` and unknown names. Cost: a search of 41 names.
pub fn named_conductor_spectra(name: &str) -> Option<(MeasuredSpectrum, MeasuredSpectrum)> {
    use super::conductor_spectra::CONDUCTOR_SPECTRA;
    let name = name.trim();
    let find = |n: &str| CONDUCTOR_SPECTRA.iter().find(|(m, ..)| *m == n).map(|&(_, eta, k)| (eta, k));
    let base = name.strip_suffix("_palik").unwrap_or(name);
    find(name).or_else(|| find(base)).or_else(|| find(&format!("{base}_palik")))
}

/// `(eta, k)` for a Mitsuba material name; `none` is a perfect mirror (eta 0, k 1). Mitsuba's
/// `_palik` variants map to the same data.
pub fn named_conductor(name: &str) -> Option<(Rgb, Rgb)> {
    let name = name.trim();
    if name == "none" {
        return Some((Rgb::BLACK, Rgb::WHITE));
    }
    let base = name.strip_suffix("_palik").unwrap_or(name);
    CONDUCTORS.iter().find(|(n, ..)| *n == base).map(|(_, e, k)| (Rgb::from_array(*e), Rgb::from_array(*k)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_metals() {
        let (eta, k) = named_conductor("Cu").unwrap();
        assert!((eta.r - 0.2004377).abs() < 1e-5 && (k.b - 2.142188).abs() < 1e-5);
        assert!(named_conductor("Ni_palik").is_some());
        assert_eq!(named_conductor("none").unwrap(), (Rgb::BLACK, Rgb::WHITE));
        assert!(named_conductor("Unobtainium").is_none());
    }

    /// Every name with RGB values has measured spectra covering the visible range, and the
    /// spectra agree with the RGB values where they are sampled (copper's eta in red, gold's k
    /// in blue: within the spread of a channel over its band).
    #[test]
    fn named_spectra_cover_every_named_conductor() {
        for name in CONDUCTOR_NAMES.split(", ").filter(|&n| n != "none") {
            let (eta, k) = named_conductor_spectra(name).unwrap_or_else(|| panic!("{name}"));
            for s in [eta, k] {
                assert!(s.len() >= 2 && s.windows(2).all(|w| w[0].0 < w[1].0), "{name}");
                assert!(s.iter().all(|&(_, v)| v.is_finite() && v >= 0.0), "{name}");
            }
            assert!(named_conductor_spectra(&format!("{name}_palik")).is_some(), "{name}_palik");
        }
        assert!(named_conductor_spectra("none").is_none() && named_conductor_spectra("Unobtainium").is_none());
        let at = |s: &[(f32, f32)], nm: f32| {
            let i = s.iter().position(|&(w, _)| w >= nm).unwrap();
            let ((w0, v0), (w1, v1)) = (s[i - 1], s[i]);
            v0 + (v1 - v0) * (nm - w0) / (w1 - w0)
        };
        let (cu_eta, _) = named_conductor_spectra("Cu").unwrap();
        assert!((at(cu_eta, 650.0) - 0.214).abs() < 0.05, "{}", at(cu_eta, 650.0));
        let (_, au_k) = named_conductor_spectra("Au").unwrap();
        assert!((at(au_k, 450.0) - 1.6).abs() < 0.3, "{}", at(au_k, 450.0));
    }
}
