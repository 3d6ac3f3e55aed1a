//! Estimators are unbiased at every sample count, not only at the multiples of a pass that the
//! other tests happen to use: the progressive photon mapper at 1, 2, 3, 5 and 7 samples per
//! pixel (passes of 1, 1, 2, 4, … samples, the last one cut short), on a scene whose light is
//! largely indirect and caustic.

mod common;

use caustica::image_io::Image;
use common::*;

/// Inside a diffuse sphere of radius 2 (no edges, whose discs a first pass's large radii would
/// darken), a glass sphere beside a small light: its caustic on the wall in view, seen at 48²
/// (box filter).
fn glass_sphere(integrator: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
            {integrator}
            {sensor}
            <shape type="sphere"><float name="radius" value="2"/><boolean name="flip_normals" value="true"/>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.55, 0.4"/></bsdf></shape>
            <shape type="sphere"><point name="center" x="0.2" y="-0.5" z="0.5"/><float name="radius" value="0.6"/>
                <bsdf type="dielectric"><float name="int_ior" value="1.5"/></bsdf></shape>
            <shape type="rectangle"><transform name="to_world"><rotate x="1" angle="90"/><scale value="0.5"/><translate x="-0.3" y="1.2" z="1.2"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0"/></bsdf>
                <emitter type="area"><rgb name="radiance" value="15"/></emitter></shape>
        </scene>"#,
        sensor = sensor("0, 0.3, -1.5", "0.3, -1.2, 1", 70.0, 48, 4)
    )
}

/// `seeds` renders at `spp` (seeds 100…).
fn renders(xml: &str, spp: u32, seeds: u64) -> Vec<Image> {
    let session = load(xml).unwrap();
    (0..seeds).map(|k| render_scene(&session, spp, 100 + k, None).swap_remove(0)).collect()
}

/// Mean of all channels of several images.
fn mean_of(images: &[Image]) -> f64 {
    images.iter().map(mean).sum::<f64>() / images.len() as f64
}

/// The photon mapper with `photons` global and caustic photons per pass and the other
/// parameters `extra`.
fn photon_mapper(photons: (u32, u32), extra: &str) -> String {
    glass_sphere(&format!(
        r#"<integrator type="photonmapper"><integer name="photons_per_pass" value="{}"/><integer name="caustic_photons_per_pass" value="{}"/>{extra}</integrator>"#,
        photons.0, photons.1
    ))
}

/// Against the path tracer, image mean and blocks: the passes' per-pixel counts (shadow rays,
/// gather rays, caustic estimates) are spread over the camera samples of a pass, and a render
/// whose samples do not fill whole passes must still take its share of each. The mean must be
/// within 1 %, and each 8×8 block within its noise plus the first passes' radius bias (at most
/// 6 % per block, as for every consistent estimator in the tests).
#[test]
fn progressive_photon_mapper_agrees_with_the_path_tracer_at_any_sample_count() {
    let reference = renders(&glass_sphere(r#"<integrator type="path"/>"#), 256, 8);
    let (ref_mean, ref_blocks) = (mean_of(&reference), block_stats(&reference, 8));
    let pm = photon_mapper((10_000, 40_000), "");
    let mut failed = Vec::new();
    for spp in [1, 2, 3, 5, 7] {
        let images = renders(&pm, spp, 8);
        let m = mean_of(&images);
        let (max_z, _, _) = z_scores(&block_stats(&images, 8), &ref_blocks, 0.012);
        if (m / ref_mean - 1.0).abs() > 0.01 || max_z > 5.0 {
            failed.push(format!("spp {spp}: mean {:.4} of the path tracer's, a block off by {max_z:.2}", m / ref_mean));
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("; "));
}

/// Block by block, the default counts (16 shadow rays, 8 gather rays and 4 caustic estimates
/// per 16-sample pass) at 1, 2, 3, 5 and 7 samples per pixel against one sample per pass with
/// one of each. Both render the same radii (α near 1 keeps them at the pilot's, which is the
/// same for the same seed), so they have the same expectation whatever the photon estimates'
/// bias, and any difference is the counts'.
#[test]
fn progressive_photon_mapper_counts_are_unbiased_at_any_sample_count() {
    let alpha = r#"<float name="alpha" value="0.9999"/>"#;
    let spread = photon_mapper((2_000, 4_000), alpha);
    let one_each = photon_mapper(
        (2_000, 4_000),
        &format!(
            r#"{alpha}<integer name="spp_per_pass" value="1"/><integer name="shadow_rays" value="1"/><integer name="gather_rays" value="1"/><integer name="caustic_lookups" value="1"/>"#
        ),
    );
    let mut failed = Vec::new();
    for spp in [1, 2, 3, 5, 7] {
        let a = block_stats(&renders(&spread, spp, 12), 8);
        let b = block_stats(&renders(&one_each, spp, 12), 8);
        let (max_z, z_mean, ratio) = z_scores(&a, &b, 0.0);
        if max_z > 4.5 || z_mean.abs() > 4.0 {
            failed.push(format!(
                "spp {spp}: a block is off by {max_z:.2} standard errors, the mean by {z_mean:.2} (ratio {ratio:.4})"
            ));
        }
    }
    assert!(failed.is_empty(), "{}", failed.join("; "));
}
