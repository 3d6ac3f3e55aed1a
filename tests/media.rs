//! Participating media end to end: scenes with known answers for the volumetric path tracer,
//! Mitsuba's conventions for where a medium is, and the surfaces volume integrators pass.

mod common;

use common::*;

/// A medium of albedo 1 in a `null` sphere under a uniform environment of radiance 1: light
/// is scattered but never lost, so every pixel is 1 (the white furnace), whatever the density,
/// colour of σ_t or phase function.
#[test]
fn white_furnace_with_a_scattering_medium() {
    for (sigma_t, phase) in [
        ("4", r#"<phase type="isotropic"/>"#),
        ("8, 2, 0.5", r#"<phase type="hg"><float name="g" value="0.6"/></phase>"#),
    ] {
        let xml = format!(
            r#"<scene version="3.0.0">
                <integrator type="volpath"><integer name="max_depth" value="-1"/><integer name="rr_depth" value="1000"/></integrator>
                {}
                <medium type="homogeneous" id="fog">
                    <rgb name="sigma_t" value="{sigma_t}"/><rgb name="albedo" value="1"/>{phase}
                </medium>
                <shape type="sphere"><float name="radius" value="1"/><bsdf type="null"/><ref name="interior" id="fog"/></shape>
                <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
            </scene>"#,
            sensor("0, 0, 4", "0, 0, 0", 20.0, 8, 1)
        );
        let session = load(&xml).unwrap();
        let img = &render_scene(&session, 256, 3, None)[0];
        let m = mean(img);
        assert!((m - 1.0).abs() < 0.01, "σ_t {sigma_t}: furnace mean {m}, expected 1");
        for p in &img.pixels {
            assert!(p.is_finite() && p.max_channel() < 2.0, "σ_t {sigma_t}: pixel {p:?}");
        }
    }
}

/// An absorbing slab seen along its normal against a white sky: `exp(−σ_t d)` per channel.
#[test]
fn absorbing_slab_transmits_exp_minus_sigma_d() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="volpathmis"/>
            {}
            <medium type="homogeneous" id="ink">
                <rgb name="sigma_t" value="0.2, 0.7, 1.5"/><rgb name="albedo" value="0"/><float name="scale" value="2"/>
            </medium>
            <shape type="cube">
                <transform name="to_world"><scale x="10" y="10" z="0.5"/></transform>
                <bsdf type="null"/><ref name="interior" id="ink"/>
            </shape>
            <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
        </scene>"#,
        sensor("0, 0, 5", "0, 0, 0", 0.5, 4, 1)
    );
    let session = load(&xml).unwrap();
    let img = &render_scene(&session, 4096, 1, None)[0];
    // optical depths 0.4, 1.4 and 3 through the unit thickness
    let want = [0.2f64, 0.7, 1.5].map(|s| (-s * 2.0).exp());
    for c in 0..3 {
        let m = img.pixels.iter().map(|p| p[c] as f64).sum::<f64>() / img.pixels.len() as f64;
        // a binary estimate per sample: about 0.6 % standard error in the densest channel
        assert!((m / want[c] - 1.0).abs() < 0.025, "channel {c}: {m} vs {}", want[c]);
    }
}

/// A heterogeneous medium fills the box of its extinction volume and nothing else (Mitsuba 3:
/// a colour is a `constvolume` over the unit cube `[0,1]³` unless placed by `to_world`); in a
/// Mitsuba 0.6 scene a constant density fills the whole shape.
#[test]
fn heterogeneous_media_fill_their_volume_box() {
    let scene = |version: &str, sigma: &str| {
        format!(
            r#"<scene version="{version}">
                <integrator type="volpath"/>
                {}
                <medium type="heterogeneous" id="m">{sigma}<rgb name="albedo" value="0"/></medium>
                <shape type="cube">
                    <transform name="to_world"><scale value="2"/><translate x="0.5" y="0.5" z="0.5"/></transform>
                    <bsdf type="null"/><ref name="interior" id="m"/>
                </shape>
                <emitter type="constant"><rgb name="radiance" value="1"/></emitter>
            </scene>"#,
            sensor("0.5, 0.5, 6", "0.5, 0.5, 0", 0.5, 4, 1)
        )
    };
    // every case has optical depth 1 if the medium is where Mitsuba puts it; elsewhere the
    // depth would be 4, 2 or 1/4
    let check = |xml: String, depth: f32, what: &str| {
        let session = load(&xml).unwrap();
        let m = mean(&render_scene(&session, 1024, 1, None)[0]);
        let want = (-depth as f64).exp();
        // a binary estimate per sample, 16384 samples: about 1 % standard error
        assert!((m / want - 1.0).abs() < 0.045, "{what}: {m}, expected exp(−{depth}) = {want}");
    };
    // σ_t = 1 over the unit cube only: one unit of the four-unit path through the shape
    check(scene("3.0.0", r#"<rgb name="sigma_t" value="1"/>"#), 1.0, "colour σ_t");
    // a placed constvolume of σ_t 0.5: [−1,1] in z after to_world, two units of the path
    check(
        scene(
            "3.0.0",
            r#"<volume type="constvolume" name="sigma_t"><rgb name="value" value="0.5"/>
                <transform name="to_world"><scale value="2"/><translate x="-0.5" y="-0.5" z="-1"/></transform></volume>"#,
        ),
        1.0,
        "placed constvolume",
    );
    check(
        scene("0.6.0", r#"<volume type="constvolume" name="density"><float name="value" value="0.25"/></volume>"#),
        1.0,
        "Mitsuba 0.6 density",
    );
}

/// A point light above a `thindielectric` sheet over a diffuse floor, direct light only
/// (`max_depth` 2): as in Mitsuba's volpath, the sheet's straight-through transmission is a
/// null component, so shadow rays pass it weighted by `1 − R` (the sheet's reflectance with
/// its internal reflections) and the crossing is not a bounce.
#[test]
fn volpath_passes_thin_dielectric_sheets_as_null_components() {
    let xml = format!(
        r#"<scene version="3.0.0">
            <integrator type="volpath"><integer name="max_depth" value="2"/></integrator>
            {}
            <shape type="rectangle">
                <transform name="to_world"><scale value="100"/><rotate x="1" angle="-90"/></transform>
                <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
            </shape>
            <shape type="rectangle">
                <transform name="to_world"><scale value="100"/><rotate x="1" angle="90"/><translate y="1"/></transform>
                <bsdf type="thindielectric"><float name="int_ior" value="1.5"/></bsdf>
            </shape>
            <emitter type="point"><point name="position" x="0" y="2" z="0"/><rgb name="intensity" value="10"/></emitter>
        </scene>"#,
        sensor("0, 0.5, 0.3", "0, 0, 0", 0.5, 2, 1)
    );
    let session = load(&xml).unwrap();
    let m = mean(&render_scene(&session, 16, 1, None)[0]);
    // normal incidence: R = ((1.5 − 1)/(1.5 + 1))² = 0.04, sheet R' = R + (1−R)²R/(1−R²)
    let r = 0.04f64;
    let r_sheet = r + (1.0 - r) * (1.0 - r) * r / (1.0 - r * r);
    let want = 0.5 / std::f64::consts::PI * 10.0 / 4.0 * (1.0 - r_sheet);
    assert!((m / want - 1.0).abs() < 0.01, "floor radiance {m}, expected {want}");
}

/// Shadow rays that cross `null` boundaries are aimed again at their end point after each
/// crossing: far from the origin the crossing's offset is larger than the ray's margin short
/// of the light, and a ray kept on its old line would hit a tilted light's own surface. The
/// floor is lit the same with and without an index-matched sheet between it and the light.
#[test]
fn null_sheets_do_not_shadow_tilted_area_lights_far_from_the_origin() {
    let scene = |sheet: &str| {
        format!(
            r#"<scene version="3.0.0">
                <integrator type="volpath"><integer name="max_depth" value="2"/></integrator>
                {}
                <shape type="rectangle">
                    <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/><translate x="60" z="60"/></transform>
                    <bsdf type="diffuse"/>
                </shape>
                {sheet}
                <shape type="rectangle">
                    <transform name="to_world"><scale value="0.5"/><rotate x="1" angle="135"/><translate x="60" y="2" z="60"/></transform>
                    <emitter type="area"><rgb name="radiance" value="5"/></emitter>
                </shape>
            </scene>"#,
            sensor("60, 0.8, 61.5", "60, 0, 60", 60.0, 8, 1)
        )
    };
    let sheet = r#"<shape type="rectangle">
            <transform name="to_world"><scale value="5"/><rotate x="1" angle="-90"/><translate x="60" y="1.2" z="60"/></transform>
            <bsdf type="null"/>
        </shape>"#;
    let plain = mean(&render_scene(&load(&scene("")).unwrap(), 64, 5, None)[0]);
    let with_sheet = mean(&render_scene(&load(&scene(sheet)).unwrap(), 64, 5, None)[0]);
    assert!(plain > 0.01, "the floor is lit: {plain}");
    assert!((with_sheet / plain - 1.0).abs() < 0.005, "with the sheet {with_sheet}, without {plain}");
}

/// A glowing ball of fog (albedo 0.9, optical radius 2) over a floor, under a point light:
/// progressive volumetric photon mapping (`sppm`) agrees with the volumetric path tracer. Half
/// of the ball's light is multiple scattering, which only the volume photon map carries; the
/// floor is lit through the ball, which only attenuated photons and shadow rays get right.
/// The photon mapper, whose final gathering and caustic map are surface estimates, refuses
/// the scene and names the integrators that render it.
#[test]
fn sppm_agrees_with_volpath_in_a_ball_of_fog() {
    let sppm = r#"<integrator type="sppm"><integer name="photon_count" value="40000"/></integrator>"#;
    assert_like_volpath("fog ball", &fog_ball(sppm), &fog_ball(r#"<integrator type="volpath"/>"#));
    let e = load(&fog_ball(r#"<integrator type="photonmapper"/>"#)).err().expect("refused").to_string();
    assert!(e.contains("does not render participating media") && e.contains("sppm"), "{e}");
    let mut s = load(&fog_ball(r#"<integrator type="volpath"/>"#)).unwrap();
    assert!(s.set_integrator("photonmapper").is_err());
}

/// The ball of fog over a rough metal floor with `max_depth` 3 (light, two scattering events,
/// camera): in the floor's reflection the ball's segments are two from the camera, so the beam
/// estimate there may read photons of one segment only, which the photon tracer (stopping
/// photons at `max_depth − 1`) does not prevent. Without the photons' depth the estimate adds
/// the multiple scattering the limit cuts (9 % of the image here).
#[test]
fn sppm_honours_a_short_max_depth_in_fog() {
    let metal = r#"<bsdf type="roughconductor"><float name="alpha" value="0.2"/></bsdf>"#;
    let volpath = r#"<integrator type="volpath"><integer name="max_depth" value="3"/></integrator>"#;
    let sppm = r#"<integrator type="sppm"><integer name="max_depth" value="3"/><integer name="photon_count" value="40000"/></integrator>"#;
    assert_like_volpath("max_depth 3", &fog_ball_on(sppm, metal), &fog_ball_on(volpath, metal));
}

/// A glowing ball of fog (albedo 0.9, optical radius 2) over a diffuse floor, under a point
/// light, at 24² with `integrator`.
fn fog_ball(integrator: &str) -> String {
    fog_ball_on(integrator, r#"<bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>"#)
}

/// [`fog_ball`] over a floor of BSDF `floor`.
fn fog_ball_on(integrator: &str, floor: &str) -> String {
    let fog = r#"<medium type="homogeneous" id="fog"><rgb name="sigma_t" value="2"/><rgb name="albedo" value="0.9"/></medium>"#;
    common::fog_ball_scene(integrator, fog, floor)
}

/// A light inside fog that a `thindielectric` bubble holds, with a short `max_depth`: SPPM
/// follows Mitsuba's volpath, so the bubble's straight-through transmission is not a bounce
/// (and shadow rays pass it), and photons leave the light in the fog around it although the
/// light's shape names no medium (they start in the medium its boundaries give).
#[test]
fn sppm_handles_a_light_inside_a_thin_bubble_of_fog() {
    let scene = |integrator: &str| {
        format!(
            r#"<scene version="3.0.0">
                {integrator}
                {}
                <medium type="homogeneous" id="fog">
                    <rgb name="sigma_t" value="1.5"/><rgb name="albedo" value="0.8"/>
                </medium>
                <shape type="sphere">
                    <point name="center" x="0" y="1" z="0"/><float name="radius" value="1"/>
                    <bsdf type="thindielectric"/><ref name="interior" id="fog"/>
                </shape>
                <shape type="sphere">
                    <point name="center" x="0.2" y="1.1" z="0"/><float name="radius" value="0.15"/>
                    <emitter type="area"><rgb name="radiance" value="8"/></emitter>
                </shape>
                <shape type="rectangle">
                    <transform name="to_world"><scale value="3"/><rotate x="1" angle="-90"/></transform>
                    <bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>
                </shape>
            </scene>"#,
            sensor("0, 1.6, 4.5", "0, 0.7, 0", 45.0, 24, 1)
        )
    };
    let volpath = r#"<integrator type="volpath"><integer name="max_depth" value="4"/></integrator>"#;
    let pm = r#"<integrator type="sppm"><integer name="max_depth" value="4"/><integer name="photon_count" value="40000"/></integrator>"#;
    assert_like_volpath("bubble", &scene(pm), &scene(volpath));
}

/// SPPM's renders of `sppm` (8 seeds, 16 iterations) against volpath's of `volpath` (8 seeds,
/// 256 samples), per 6×6 block by Welch's z: SPPM, a consistent estimator, may keep at most
/// 6 % of bias per block (5 × 1.2 %) and 1 % in the image mean (4 × 0.25 %), beyond both
/// estimates' noise.
fn assert_like_volpath(what: &str, sppm: &str, volpath: &str) {
    let runs = |xml: &str, spp: u32| -> Vec<caustica::image_io::Image> {
        let session = load(xml).unwrap();
        (0..8).map(|seed| render_scene(&session, spp, 40 + seed, None).swap_remove(0)).collect()
    };
    let (a, b) = (block_stats(&runs(sppm, 16), 6), block_stats(&runs(volpath, 256), 6));
    let (max_z, _, ratio) = z_scores(&a, &b, 0.012);
    let (_, z_mean, _) = z_scores(&a, &b, 0.0025);
    assert!(
        max_z < 5.0 && z_mean.abs() < 4.0,
        "{what}: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}"
    );
}

/// The camera in a medium without bounds whose channels differ a hundredfold (σ_t = 1, 0.002,
/// 0.004), a point light 100 away to the side: single scattering (`max_depth` 2) along rays
/// that never hit anything, most of it from near where the rays pass the light. SPPM takes
/// the whole infinite segment, in every channel, as volpath does; a segment cut where the mean
/// channel's transmittance is negligible (30/σ̄ = 90) misses the thin channels' light.
#[test]
fn sppm_takes_an_unbounded_chromatic_segment_whole() {
    let scene = |integrator: &str| {
        format!(
            r#"<scene version="3.0.0">
                {integrator}
                <medium type="homogeneous" id="fog"><rgb name="sigma_t" value="1, 0.002, 0.004"/><rgb name="albedo" value="0.8"/></medium>
                <sensor type="perspective"><float name="fov" value="10"/>
                    <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, -1" up="0, 1, 0"/></transform>
                    <ref id="fog"/>
                    <sampler type="independent"><integer name="sample_count" value="4"/></sampler>
                    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
                </sensor>
                <shape type="sphere"><point name="center" x="0" y="-50" z="0"/><float name="radius" value="0.1"/></shape>
                <emitter type="point"><point name="position" x="25" y="0" z="-100"/><rgb name="intensity" value="1000"/><ref id="fog"/></emitter>
            </scene>"#
        )
    };
    let channels = |xml: &str, spp: u32| -> [f64; 3] {
        let img = render_scene(&load(xml).unwrap(), spp, 4, None).swap_remove(0);
        let n = img.pixels.len() as f64;
        [0, 1, 2].map(|c| img.pixels.iter().map(|p| p.to_array()[c] as f64).sum::<f64>() / n)
    };
    let v = channels(&scene(r#"<integrator type="volpath"><integer name="max_depth" value="2"/></integrator>"#), 16384);
    let s = channels(
        &scene(
            r#"<integrator type="sppm"><integer name="max_depth" value="2"/><integer name="photon_count" value="1000"/></integrator>"#,
        ),
        1024,
    );
    // the dense channel sees nothing; the thin ones about 0.011 and 0.016 (a numerical
    // integral of the single-scattering formula gives 0.01091 and 0.01640)
    assert!(v[0] < 1e-6 && s[0] < 1e-6, "{v:?} {s:?}");
    for c in 1..3 {
        assert!((s[c] / v[c] - 1.0).abs() < 0.03, "channel {c}: sppm {} against volpath {}", s[c], v[c]);
    }
}

/// SPPM estimates single scattering along a beam emitter by emitter up to 16 emitters, and
/// with one emitter chosen by sampling weight beyond: both are unbiased, so adding a 17th,
/// negligible light changes the method and not the image.
#[test]
fn sppm_single_scattering_is_continuous_in_the_number_of_emitters() {
    let lights = |n: usize| -> String {
        let mut s = String::new();
        for i in 0..n {
            let (x, z) = ((i % 4) as f32 - 1.5, (i / 4) as f32 - 1.5);
            let intensity = if i < 16 { 1.5 } else { 1e-6 };
            s += &format!(
                r#"<emitter type="point"><point name="position" x="{x}" y="3.2" z="{z}"/><rgb name="intensity" value="{intensity}"/></emitter>"#
            );
        }
        s
    };
    let runs = |n: usize| {
        let xml = fog_ball(r#"<integrator type="sppm"><integer name="max_depth" value="2"/><integer name="photon_count" value="1000"/></integrator>"#)
            .replace(r#"<emitter type="point"><point name="position" x="1.5" y="3.5" z="1"/><rgb name="intensity" value="20"/></emitter>"#, &lights(n));
        assert_eq!(xml.matches("<emitter").count(), n);
        let session = load(&xml).unwrap();
        (0..8).map(|seed| render_scene(&session, 16, 70 + seed, None).swap_remove(0)).collect::<Vec<_>>()
    };
    let (sixteen, seventeen) = (block_stats(&runs(16), 6), block_stats(&runs(17), 6));
    let (max_z, z_mean, ratio) = z_scores(&seventeen, &sixteen, 0.002);
    assert!(
        max_z < 5.0 && z_mean.abs() < 4.0,
        "17 lights against 16: max |z| {max_z:.2}, z of the mean {z_mean:.2}, ratio {ratio:.4}"
    );
}
