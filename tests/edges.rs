//! Estimates near edges: where a room's walls, floor and ceiling meet, a photon estimate's disc
//! reaches over the edge and finds photons only on its own side. Divided by the whole disc, the
//! band along every edge came out dark (SPPM 3-5 %, the photon mapper's gathering 1-2 % at
//! 256²), a bias that decays far slower than the rest of the image's. The estimates divide by
//! the disc's part on the surface instead; the band must agree with the path tracer like the
//! rest of the image, at a short and at a longer budget.

mod common;

use caustica::image_io::Image;
use caustica::math::Vec2;
use common::*;

/// A closed 6×6×6 box of coloured walls under a ceiling light, seen into one of its lower
/// corners from close by (32², box filter), so that a photon disc spans a few pixels.
fn corner(integrator: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            {}
            <shape type="cube"><transform name="to_world"><scale value="3"/></transform><boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.5, 0.3"/></bsdf></shape>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.6"/><translate y="2.99"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="15"/></emitter></shape>
        </scene>"#,
        sensor("1.6, -1.6, 1.6", "3, -3, 3", 40.0, 32, 4)
    )
}

/// Pixels within 1.5 pixels of an edge: those whose 3×3 film positions 1.5 pixels apart see
/// more than one face of the box.
fn edge_band(xml: &str) -> Vec<bool> {
    let session = load(xml).unwrap();
    let (w, h) = session.sensor().resolution();
    let mut band = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let mut faces = Vec::new();
            for dy in [-1.5f32, 0.0, 1.5] {
                for dx in [-1.5f32, 0.0, 1.5] {
                    let film = Vec2::new(x as f32 + 0.5 + dx, y as f32 + 0.5 + dy);
                    let ray = session.sensor().ray(film, Vec2::splat(0.5), 0.0);
                    if let Some(si) = session.scene().intersect(&ray) {
                        let n = si.ng.normalize();
                        if !faces.iter().any(|f: &caustica::math::Vec3| f.dot(n) > 0.99) {
                            faces.push(n);
                        }
                    }
                }
            }
            band.push(faces.len() > 1);
        }
    }
    band
}

/// The mean of `images` over the pixels `mask` selects (or leaves out, `inside` false).
fn masked_mean(images: &[Image], mask: &[bool], inside: bool) -> f64 {
    let mut sum = 0.0;
    let mut n = 0usize;
    for img in images {
        for (p, &m) in img.pixels.iter().zip(mask) {
            if m == inside {
                sum += p.mean() as f64;
                n += 1;
            }
        }
    }
    sum / n as f64
}

fn renders(xml: &str, spp: u32, seeds: std::ops::Range<u64>) -> Vec<Image> {
    let session = load(xml).unwrap();
    seeds.map(|s| render_scene(&session, spp, s, None).swap_remove(0)).collect()
}

#[test]
fn bands_along_edges_agree_with_the_path_tracer() {
    let band = edge_band(&corner(r#"<integrator type="path"/>"#));
    let in_band = band.iter().filter(|&&b| b).count();
    assert!(in_band > 150 && in_band < 700, "{in_band} pixels along the edges");
    let reference = renders(&corner(r#"<integrator type="path"/>"#), 256, 0..8);
    let (ref_band, ref_rest) = (masked_mean(&reference, &band, true), masked_mean(&reference, &band, false));
    let mut failed = Vec::new();
    for (name, integrator, budgets) in [
        (
            "photonmapper",
            r#"<integrator type="photonmapper"><integer name="photons_per_pass" value="50000"/><integer name="caustic_photons_per_pass" value="0"/></integrator>"#,
            [8u32, 48],
        ),
        ("sppm", r#"<integrator type="sppm"><integer name="photon_count" value="20000"/></integrator>"#, [8, 48]),
    ] {
        for spp in budgets {
            let images = renders(&corner(integrator), spp, 10..14);
            let band_ratio = masked_mean(&images, &band, true) / ref_band;
            let rest_ratio = masked_mean(&images, &band, false) / ref_rest;
            eprintln!("{name} at {spp}: band {band_ratio:.4}, rest {rest_ratio:.4}");
            // the band like the rest of the image (within 1.5 %, whatever the first passes'
            // bias there), and within 2 % of the path tracer
            if (band_ratio / rest_ratio - 1.0).abs() > 0.015 || (band_ratio - 1.0).abs() > 0.02 {
                failed.push(format!(
                    "{name} at {spp} spp: band {band_ratio:.4} of the path tracer's, rest {rest_ratio:.4}"
                ));
            }
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("; "));
}
